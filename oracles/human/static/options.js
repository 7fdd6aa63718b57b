// Plotly views of a query's options against the demonstration, shared by the choice and
// ranking screens. DATA: {dim, axes: [name, ...], options: [[[x, y, z], ...], ...],
// demonstration: [...] | null}.
"use strict";

const OPTION_COLORS = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b"];

function optionTraces(DATA, i, bold) {
  const t = [];
  const line = (xyz, name, style) => {
    const tr = {x: xyz.map((p) => p[0]), y: xyz.map((p) => p[1]), mode: "lines", name: name,
                line: style, type: DATA.dim >= 3 ? "scatter3d" : "scatter"};
    if (DATA.dim >= 3) tr.z = xyz.map((p) => p[2]);
    return tr;
  };
  if (DATA.demonstration) t.push(line(DATA.demonstration, "demonstration",
                                      {color: "black", dash: "dash", width: 3}));
  DATA.options.forEach((xyz, j) => {
    if (j === i || bold === "all")
      t.push(line(xyz, `option ${j + 1}`,
                  {width: j === i ? 6 : 2, color: OPTION_COLORS[j % OPTION_COLORS.length]}));
  });
  return t;
}

// Axis titles: DATA.axes names the coordinates (with units), e.g. ["x [m]", "y [m]", "z [m]"].
function plotLayout(DATA, title) {
  const axes = DATA.axes || ["x", "y", "z"];
  const axis = (j) => ({title: {text: axes[j] || "", font: {size: 11}}});
  const layout = {margin: {l: 0, r: 0, t: 24, b: 0}, showlegend: false,
                  title: {text: title, font: {size: 12}}};
  // the camera a little farther than plotly's default, so the axis titles fit a small card
  if (DATA.dim >= 3) layout.scene = {xaxis: axis(0), yaxis: axis(1), zaxis: axis(2),
                                     camera: {eye: {x: 1.75, y: 1.75, z: 1.3}}};
  else Object.assign(layout, {xaxis: axis(0), yaxis: axis(1),
                              margin: {l: 48, r: 4, t: 24, b: 36}});
  return layout;
}

// One small plot per option card (#plot0, #plot1, ...).
function plotOptions(DATA) {
  DATA.options.forEach((_, i) => Plotly.newPlot(`plot${i}`, optionTraces(DATA, i),
                                                 plotLayout(DATA, ""), {displayModeBar: false}));
}

// The large preview (#preview-plot) of option i; marks its card (#option<i>).
function previewOption(DATA, i) {
  document.querySelectorAll(".card").forEach((c) => c.classList.remove("previewed"));
  document.getElementById(`option${i}`).classList.add("previewed");
  document.getElementById("preview-title").textContent = `Preview: option ${i + 1}`;
  Plotly.react("preview-plot", optionTraces(DATA, i),
               plotLayout(DATA, `option ${i + 1} against the demonstration`),
               {displayModeBar: false});
}

// A choice or ranking of segments: mark option i's card (#option<i>) and replay its clip.
function previewClip(i) {
  document.querySelectorAll(".card").forEach((c) => c.classList.remove("previewed"));
  document.getElementById(`option${i}`).classList.add("previewed");
  replay(`video${i}`);
}
