"""Shared CLI helpers: atomic output files, the configuration from the options."""

import argparse
import os
import stat
import threading

import pytest

from gear_vibration_sim.cli.common import atomic_output, config_from_args


def test_atomic_output_is_renamed_only_on_success_with_the_usual_mode(tmp_path):
    target = tmp_path / "sub" / "out.csv"
    umask = os.umask(0o022)
    try:
        with atomic_output(target) as tmp:
            tmp.write_text("a,b\n")
            assert not target.exists()
    finally:
        os.umask(umask)
    assert target.read_text() == "a,b\n"
    assert stat.S_IMODE(target.stat().st_mode) == 0o644
    with pytest.raises(RuntimeError), atomic_output(tmp_path / "failed.csv") as tmp:
        tmp.write_text("half")
        raise RuntimeError("boom")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sub"]


def test_the_folders_a_failed_output_made_are_removed_and_others_kept(tmp_path):
    """A command that fails leaves no folder it made for its output (the folders of a
    mistyped --out were left, empty); a folder that was there, or that something else
    filled meanwhile, stays."""
    with pytest.raises(RuntimeError), atomic_output(tmp_path / "a" / "b" / "out.csv") as tmp:
        assert tmp.parent == tmp_path / "a" / "b"
        raise RuntimeError("boom")
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(RuntimeError), atomic_output(tmp_path / "c" / "d" / "out.csv"):
        (tmp_path / "c" / "other.txt").write_text("kept")
        raise RuntimeError("boom")
    assert sorted(p.relative_to(tmp_path).as_posix() for p in tmp_path.rglob("*")) == [
        "c", "c/other.txt"]


def test_a_link_keeps_pointing_at_its_target_and_a_fifo_stays_a_fifo(tmp_path):
    """The rename replaced a symbolic link by a file (its target untouched) and a FIFO or a
    device by a file (as root: /dev/full); the link's target now gets the output, a FIFO or
    device is written in place."""
    target, link = tmp_path / "target.csv", tmp_path / "link.csv"
    target.write_text("old\n")
    link.symlink_to(target)
    with atomic_output(link) as tmp:
        tmp.write_text("new\n")
    assert link.is_symlink() and target.read_text() == "new\n"
    fifo = tmp_path / "fifo.csv"
    os.mkfifo(fifo)
    got = []
    reader = threading.Thread(target=lambda: got.append(fifo.read_text()), daemon=True)
    reader.start()
    with atomic_output(fifo) as path:
        path.write_text("a,b\n")
    reader.join(timeout=10)
    assert got == ["a,b\n"] and stat.S_ISFIFO(os.stat(fifo).st_mode)
    to_fifo = tmp_path / "to_fifo.csv"             # a link to a FIFO (out.csv -> /dev/stdout)
    to_fifo.symlink_to(fifo)
    reader = threading.Thread(target=lambda: got.append(fifo.read_text()), daemon=True)
    reader.start()
    with atomic_output(to_fifo) as path:
        path.write_text("c\n")
    reader.join(timeout=10)
    assert got[-1] == "c\n" and to_fifo.is_symlink() and stat.S_ISFIFO(os.stat(fifo).st_mode)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fifo.csv", "link.csv", "target.csv",
                                                          "to_fifo.csv"]


@pytest.mark.parametrize("in_the_way", ["file", "broken link", "link loop"])
@pytest.mark.parametrize("below", [(), ("b", "c"), ("..",)])
def test_an_output_that_cannot_be_made_names_the_path_given_and_what_is_in_its_way(
        tmp_path, below, in_the_way):
    """What the system refuses to open ("afile/../x.csv" too, which realpath resolves)."""
    blocker = tmp_path / "afile"
    if in_the_way == "file":
        blocker.write_text("")
    else:
        blocker.symlink_to(tmp_path / "nowhere" if in_the_way == "broken link" else blocker)
    wanted = blocker.joinpath(*below, "x.csv")
    with pytest.raises(NotADirectoryError) as caught, atomic_output(wanted):
        pass
    assert caught.value.filename == str(wanted)
    assert f"cannot write the output: {blocker} is not a folder" in str(caught.value)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]


@pytest.mark.skipif(not os.path.isdir("/sys/kernel"), reason="needs Linux's sysfs")
def test_an_output_the_system_refuses_is_told_its_reason_and_the_path_given():
    """sysfs takes no new file, even from root (where a folder's mode would not stop it)."""
    wanted = "/sys/out.csv"
    with pytest.raises(OSError) as caught, atomic_output(wanted):
        pass
    assert caught.value.filename == wanted
    assert "cannot write the output: " in str(caught.value)
    assert not os.path.lexists(wanted)


def test_progress_bar_writes_to_the_stream_of_its_time(capsys):
    from gear_vibration_sim.cli.common import ProgressBar

    bar = ProgressBar("run", unit="s")     # sys.stderr is pytest's capture here
    for done in range(11):
        bar(done, 10.0)
    bar.done("finished")
    err = capsys.readouterr().err.splitlines()
    assert err[0] == "run [..............................]   0% 0/10 s"
    assert err[-2] == "run [##############################] 100% 10/10 s"
    assert err[-1] == "  finished" and len(err) == 12


def test_unwritable_output_and_missing_params_exit_2_without_traceback(tmp_path, capsys):
    from gear_vibration_sim.cli import main

    assert main(["surface", "--fractal-dimension", "1.5", "--out", str(tmp_path)]) == 2
    assert "error:" in capsys.readouterr().err
    assert main(["params", "--params", str(tmp_path / "missing.yaml")]) == 2
    assert "missing.yaml" in capsys.readouterr().err
    # a configuration the node would refuse at its start (an outside review: it was printed)
    for assignment, name in (("crack_depth_m=0.009", "crack_depth_m"),
                             ("crack_tooth=30", "crack_tooth"),
                             ("speed_profile=steps", "speed_profile_steps")):
        assert main(["params", "--set", assignment]) == 2
        assert f"'{name}'" in capsys.readouterr().err
    assert main(["params", "--set", "crack_depth_m=0.001"]) == 0
    assert "crack_depth_m: 0.001" in capsys.readouterr().out


@pytest.mark.parametrize("folder", ["--out", "--plot"])
def test_an_output_that_is_a_folder_stops_the_command_before_any_file(tmp_path, capsys, folder):
    """tvms --out F.csv --plot F.png with one of them a folder: exit 2 naming it, and neither
    file written (before, the plot was renamed and then the table's rename failed)."""
    from gear_vibration_sim.cli import main

    paths = {"--out": str(tmp_path / "t.csv"), "--plot": str(tmp_path / "t.png")}
    folder_path = tmp_path / ("dir.csv" if folder == "--out" else "dir.png")
    folder_path.mkdir()
    paths[folder] = str(folder_path)
    argv = ["tvms", "--revolution", "driving", "--set", "crack_depth_m=1e-3",
            "--out", paths["--out"], "--plot", paths["--plot"]]
    assert main(argv) == 2
    assert "folder" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == [folder_path.name]
    assert not list(folder_path.iterdir())


def test_an_option_typed_beats_the_params_file_and_set_beats_both(tmp_path):
    """--model torsional with a paper preset (model: gear-bearing) ran the gear-bearing model
    (an outside review): the file was applied after the subcommand's options."""
    preset = tmp_path / "p.yaml"
    preset.write_text("gear_vibration:\n  ros__parameters:\n    model: gear-bearing\n"
                      "    speed_rpm: 900.0\n")
    args = argparse.Namespace(params=preset, assignments=[])
    cfg = config_from_args(args, model="torsional")
    assert cfg["model"] == "torsional" and cfg["speed_rpm"] == 900.0
    assert config_from_args(args, model=None)["model"] == "gear-bearing"
    args.assignments = ["model=gear-bearing"]
    assert config_from_args(args, model="torsional")["model"] == "gear-bearing"


@pytest.mark.parametrize(("argv", "told"), [
    (["info", "x.mcap", "--out", "y.csv"], "info"),
    (["simulate", "--duration", "1", "--out", "a.csv", "--bogus"], "simulate"),
    (["--bogus=3", "simulate", "--duration", "1", "--out", "a.csv"], None),
])
def test_an_unknown_option_is_told_by_the_part_it_stands_in(capsys, argv, told):
    """Exit 2 with the usage and name of the command an unknown option follows (a new user's
    pass: the top-level usage and 'gear-vibration-sim: error' were printed, naming no
    command), of the tool itself for one before the command (a review)."""
    from gear_vibration_sim.cli import main

    with pytest.raises(SystemExit) as stop:
        main(argv)
    err = capsys.readouterr().err
    prog = "gear-vibration-sim" + (f" {told}" if told else "")
    assert stop.value.code == 2
    assert err.startswith(f"usage: {prog} ")
    assert f"{prog}: error: unrecognized arguments: " in err
