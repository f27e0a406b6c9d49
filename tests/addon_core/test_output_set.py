"""core/output_set.py: the headless CLI's output policy, without Blender."""
import os

import pytest

from freetalker_blender.core.output_set import OutputError, OutputSet


def test_an_input_is_refused_however_it_is_spelled(tmp_path, monkeypatch):
    timeline = tmp_path / "talk.json"
    timeline.write_text("{}")
    os.symlink(timeline, tmp_path / "link.json")
    monkeypatch.chdir(tmp_path)
    outputs = OutputSet([str(timeline)])
    for spelling in ("talk.json", "./talk.json", "link.json", "../" + tmp_path.name + "/talk.json"):
        with pytest.raises(OutputError, match="this is the input file"):
            outputs.add(spelling, (".json",), "--out")


def test_extension_duplicates_folders(tmp_path):
    outputs = OutputSet([])
    with pytest.raises(OutputError, match=r"--save x\.txt: the output must end in \.blend"):
        outputs.add("x.txt", (".blend",), "--save")
    outputs.add(tmp_path / "a.BVH", (".bvh",), "--bvh")  # extensions compare without case
    with pytest.raises(OutputError, match="the same output is named twice"):
        outputs.add(tmp_path / "a.BVH", (".bvh",), "--bvh")
    (tmp_path / "dir.npz").mkdir()
    with pytest.raises(OutputError, match="is a folder, not a file"):
        outputs.add(tmp_path / "dir.npz", (".npz",), "--npz")
    with pytest.raises(OutputError, match="folder .*missing does not exist"):
        outputs.add(tmp_path / "missing" / "a.npz", (".npz",), "--npz")


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write into any folder")
def test_an_unwritable_folder_is_refused(tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o500)
    with pytest.raises(OutputError, match="is not writable"):
        OutputSet([]).add(locked / "a.npz", (".npz",), "--npz")


def test_outputs_land_together_or_not_at_all(tmp_path):
    kept = tmp_path / "a.bvh"
    kept.write_text("the earlier take")
    outputs = OutputSet([])
    outputs.add(kept, (".bvh",), "--bvh")
    outputs.add(tmp_path / "b.npz", (".npz",), "--npz")
    with pytest.raises(KeyboardInterrupt):
        with outputs.writing() as temporary:
            with open(temporary(kept), "w") as f:
                f.write("new")
            raise KeyboardInterrupt  # Ctrl-C between the two outputs
    assert sorted(os.listdir(tmp_path)) == ["a.bvh"] and kept.read_text() == "the earlier take"
    with outputs.writing() as temporary:
        for target, text in ((kept, "new"), (tmp_path / "b.npz", "npz")):
            path = temporary(target)
            assert os.path.dirname(path) == str(tmp_path) and os.path.basename(path).startswith(".")
            with open(path, "w") as f:
                f.write(text)
        assert not (tmp_path / "b.npz").exists()  # nothing in place before the block ends
    assert sorted(os.listdir(tmp_path)) == ["a.bvh", "b.npz"] and kept.read_text() == "new"


def test_an_output_left_unwritten_is_an_error_and_nothing_lands(tmp_path):
    outputs = OutputSet([])
    outputs.add(tmp_path / "a.bvh", (".bvh",), "--bvh")
    outputs.add(tmp_path / "b.npz", (".npz",), "--npz")
    with pytest.raises(OutputError, match="nothing was written"):
        with outputs.writing() as temporary:
            open(temporary(tmp_path / "a.bvh"), "w").close()
            temporary(tmp_path / "b.npz")  # asked for, never written
    assert os.listdir(tmp_path) == []
