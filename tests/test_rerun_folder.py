"""tools/rerun_folder.py keeps the finished results asked for, and only those."""

import json


def _run(folder, names):
    (folder / "config.yaml").parent.mkdir(parents=True)
    (folder / "config.yaml").write_text("experiment: x\n")
    for name in names:
        (folder / "checkpoints" / name).mkdir(parents=True)
        (folder / "checkpoints" / name / "done.json").write_text(json.dumps({"run": name}))
        (folder / "checkpoints" / name / "model.zip").write_text("weights")


def test_left_out_runs_are_the_patterns_and_replication_follows(tmp_path, load_script):
    tool = load_script("tools/rerun_folder.py")
    src, dst = tmp_path / "old", tmp_path / "new"
    _run(src, ["T_sac_seed1", "T_mosaic_seed1", "T_weighted_mosaic_seed1"])
    _run(src / "replication", ["T_mosaic_seed9", "T_weighted_mosaic_seed9"])
    assert tool.main([str(src), str(dst), "--rerun", "*_weighted_mosaic_seed*"]) == 0
    kept = sorted(p.parent.relative_to(dst).as_posix() for p in dst.rglob("done.json"))
    assert kept == ["checkpoints/T_mosaic_seed1", "checkpoints/T_sac_seed1",
                    "replication/checkpoints/T_mosaic_seed9"]
    assert json.loads((dst / "checkpoints/T_sac_seed1/done.json").read_text()) == {
        "run": "T_sac_seed1"}
    assert not list(dst.rglob("model.zip")) and (dst / "replication/config.yaml").is_file()
    assert tool.main([str(src), str(dst), "--rerun", "x"]) == 2  # never into an old folder
    assert tool.main([str(tmp_path / "none"), str(tmp_path / "n2"), "--rerun", "x"]) == 2
