"""Bad input from Python is refused with one voice (issue 21): ValueError naming the field, FileNotFoundError /
PermissionError naming the file, TypeError for a bytes path; numpy scalars and pathlib paths are accepted."""
import os
import pathlib

import numpy as np
import pytest

import freetalker as ft

ROOT = pathlib.Path(__file__).resolve().parents[2]
DEFAULT_MODEL = ROOT / "assets/models/default.ftm"
SKELETON_JSON = ROOT / "assets/skeletons/smplx_neutral_rest_skeleton.json"
SEED_RANGE = r"'seed' must be an integer in \[0, 2\^63\)"


def talk(**second_segment):
    """Two segments; the keyword arguments go into the second one (segment 2, as messages count)."""
    return {"fps": 20, "segments": [{"start": 0.0, "end": 2.0, "text": "a person waves"},
                                    {"start": 2.0, "end": 4.0, "text": "a person bows", **second_segment}]}


@pytest.fixture(scope="module")
def files(shared):
    return {"wav": shared / "data/beat2/2_scott_0_1_1.wav", "npz": shared / "data/beat2/2_scott_0_1_1.npz",
            "bvh": shared / "data/cmu/01_01.bvh"}


@pytest.fixture
def unreadable(tmp_path):
    """A file this process may not read: mode 000, or for root (who reads those anyway) a write-only /proc file."""
    path = tmp_path / "locked.bvh"
    path.write_text("HIERARCHY\n")
    path.chmod(0)
    if not os.access(path, os.R_OK):
        return path
    proc = pathlib.Path("/proc/sys/vm/compact_memory")
    if proc.exists() and not os.access(proc, os.R_OK):
        return proc
    pytest.skip("no file here that this process cannot read")


# --- numbers in a timeline dict ---------------------------------------------------------------------------

@pytest.mark.parametrize("value, shown", [(float("nan"), "nan"), (float("inf"), "inf"), (np.float32("-inf"), "-inf")])
def test_non_finite_numbers_name_the_segment_and_field(value, shown):
    message = rf"timeline: segment 2: 'gamma' must be a finite number, got {shown}$"
    with pytest.raises(ValueError, match=message):
        ft.load_timeline(talk(gamma=value))
    with pytest.raises(ValueError, match=message):
        ft.plan_timeline(talk(gamma=value))
    with pytest.raises(ValueError, match=message):
        ft.generate(talk(gamma=value), model=DEFAULT_MODEL, steps=2)   # refused before the model loads
    with pytest.raises(ValueError, match=rf"timeline: 'fps' must be a finite number, got {shown}$"):
        ft.load_timeline({**talk(), "fps": value})


def test_numpy_scalars_are_taken_as_the_numbers_they_hold():
    timeline = {"fps": np.float64(30.0), "seed": np.uint64(11), "segments": [
        {"start_frame": np.int32(0), "end_frame": np.int64(90), "text": "a person waves", "gamma": np.float32(2.0),
         "seed": np.int64(3)}]}
    loaded = ft.load_timeline(timeline)
    segment = loaded["segments"][0]
    assert (loaded["fps"], loaded["seed"]) == (30.0, 11)
    assert (segment["start"], segment["end"], segment["gamma"], segment["seed"]) == (0.0, 3.0, 2.0, 3)
    assert ft.plan_timeline(timeline)["total_frames"] == 60


@pytest.mark.parametrize("field, value", [("gamma", np.array([1.0, 2.0, 3.0])), ("seed", np.arange(2)),
                                          ("start", np.zeros((2, 2)))])
def test_a_numpy_array_where_a_number_belongs_names_the_field(field, value):
    with pytest.raises(ValueError, match=rf"timeline: segment 2: '{field}' must be .*, got an array of [23] items"):
        ft.load_timeline(talk(**{field: value}))


@pytest.mark.parametrize("value, match", [(b"waves", "'text' must be text \\(str\\), got bytes b'waves'"),
                                          ({1, 2}, "'text' must be a number, text, bool, None, list or dict, got set")])
def test_values_json_cannot_hold_name_the_field(value, match):
    with pytest.raises(ValueError, match="timeline: segment 2: " + match):
        ft.load_timeline(talk(text=value))


def test_the_audio_config_dict_is_checked_the_same_way():
    assert ft.audio_feature_config({"pitch_floor": np.float32(100.0)})["pitch_floor"] == 100.0
    with pytest.raises(ValueError, match="audio feature config: 'pitch_floor' must be a finite number, got nan"):
        ft.audio_feature_config({"pitch_floor": float("nan")})


# --- seeds ------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("seed", [-1, 2**63, 2**64, True, 1.0, "7"])
def test_a_seed_argument_outside_the_range_is_a_value_error(seed):
    with pytest.raises(ValueError, match=SEED_RANGE + ", got " + repr(seed).replace("(", r"\(")):
        ft.generate(talk(), model=DEFAULT_MODEL, steps=2, seed=seed)   # refused before the model loads


@pytest.mark.parametrize("seed", [-1, 2**63, 2**64, 1.5])
def test_a_seed_in_the_timeline_outside_the_range_names_where(seed):
    with pytest.raises(ValueError, match="timeline: segment 2: " + SEED_RANGE):
        ft.load_timeline(talk(seed=seed))
    with pytest.raises(ValueError, match="timeline: " + SEED_RANGE):
        ft.load_timeline({**talk(), "seed": seed})


def test_the_largest_seed_and_numpy_values_generate():
    assert ft.load_timeline({**talk(), "seed": 2**63 - 1})["seed"] == 2**63 - 1
    timeline = {"fps": np.float32(20.0), "segments": [
        {"start": 0.0, "end": np.float64(3.5), "text": "a person waves", "gamma": np.float32(2.0)}]}
    motion = ft.generate(timeline, model=DEFAULT_MODEL, steps=2, seed=np.int64(2**63 - 1), second_take=False)
    assert motion["rotations"].shape == (70, 55, 4) and np.isfinite(motion["joints"]).all()
    assert motion["report"]["seed"] == 2**63 - 1


# --- paths ------------------------------------------------------------------------------------------------

def readers():
    """Every function that reads a named file, as (name, call on a path)."""
    return [
        ("read_bvh", lambda p: ft.read_bvh(p)),
        ("load_motion", lambda p: ft.load_motion(p)),
        ("read_npy", lambda p: ft.read_npy(p)),
        ("read_npz", lambda p: ft.read_npz(p)),
        ("read_smplx_npz", lambda p: ft.read_smplx_npz(p)),
        ("decode_audio", lambda p: ft.decode_audio(p)),
        ("audio_features", lambda p: ft.audio_features(p)),
        ("load_timeline", lambda p: ft.load_timeline(p)),
        ("plan_timeline", lambda p: ft.plan_timeline(p)),
        ("Skeleton.from_json_file", lambda p: ft.Skeleton.from_json_file(p)),
        ("SmplxModel.load", lambda p: ft.SmplxModel.load(p)),
        ("ClipTokenizer.load", lambda p: ft.ClipTokenizer.load(p)),
        ("text_embeddings", lambda p: ft.text_embeddings(p, ["waves"])),
        ("TextModel", lambda p: ft.TextModel(p)),
    ]


def writers(skeleton):
    clip = ft.MotionClip(3)   # three frames of the rest pose
    motion = ft.SmplxMotion()
    motion.clip = clip
    return [
        ("write_npy", lambda p: ft.write_npy(p, np.arange(3.0))),
        ("write_npz", lambda p: ft.write_npz(p, {"a": np.arange(3.0)})),
        ("write_smplx_bvh", lambda p: ft.write_smplx_bvh(p, skeleton, clip)),
        ("write_smplx_npz", lambda p: ft.write_smplx_npz(p, motion)),
    ]


READERS = [name for name, _ in readers()]


class BytesPath:
    """An os.PathLike whose path is bytes, which the module refuses like bytes itself."""

    def __init__(self, path):
        self.path = os.fsencode(path)

    def __fspath__(self):
        return self.path


@pytest.mark.parametrize("make_path", [pathlib.Path, str])
def test_every_reader_and_writer_takes_str_and_pathlib(make_path, files, skeleton, tmp_path):
    assert ft.read_bvh(make_path(files["bvh"])).num_frames > 0
    assert ft.load_motion(make_path(files["npz"])).frames == 1906
    assert ft.read_smplx_npz(make_path(files["npz"])).clip.frames == 1906
    assert "poses" in ft.read_npz(make_path(files["npz"]))
    assert ft.decode_audio(make_path(files["wav"]))[1]["sample_rate"] == 16000
    assert ft.audio_features(make_path(files["wav"])).shape[1] == ft.AUDIO_FEATURE_DIM
    assert ft.Skeleton.from_json_file(make_path(SKELETON_JSON)).num_joints == 55
    for name, write in writers(skeleton):
        path = tmp_path / f"{name}.out"
        write(make_path(path))
        assert path.stat().st_size > 0, name
    assert ft.read_npy(make_path(tmp_path / "write_npy.out")).tolist() == [0.0, 1.0, 2.0]
    timeline = tmp_path / "talk.json"
    timeline.write_text('{"segments": [{"start": 0, "end": 4, "audio": "%s"}]}' % files["wav"])
    assert ft.load_timeline(make_path(timeline))["segments"][0]["audio"] == str(files["wav"])
    assert ft.load_timeline(talk(audio=make_path(files["wav"].name)), base_dir=make_path(files["wav"].parent))


def test_model_paths_take_pathlib():
    assert ft.text_embeddings(DEFAULT_MODEL, ["a person waves"]).shape[0] == 1


@pytest.mark.parametrize("name", READERS)
@pytest.mark.parametrize("as_bytes", [os.fsencode, BytesPath])
def test_a_bytes_path_is_refused_naming_it(name, as_bytes, files):
    read = dict(readers())[name]
    with pytest.raises(TypeError, match=r"01_01\.bvh'.*: a path must be a str or os\.PathLike .*not bytes"):
        read(as_bytes(str(files["bvh"])))


def test_a_bytes_path_is_refused_by_writers_and_never_taken_for_samples(tmp_path, skeleton, files):
    for name, write in writers(skeleton):
        with pytest.raises(TypeError, match="not bytes"):
            write(os.fsencode(tmp_path / f"{name}.out"))
    assert not list(tmp_path.iterdir())
    with pytest.raises(TypeError, match=r"2_scott_0_1_1\.wav'.*not bytes"):
        ft.audio_features(os.fsencode(files["wav"]))   # once read as a buffer of samples
    with pytest.raises(ValueError, match="samples: expected a 1-D array of mono samples, got b'"):
        ft.track_pitch(os.fsencode(files["wav"]))


@pytest.mark.parametrize("name", READERS)
def test_a_missing_file_is_file_not_found_naming_it(name, tmp_path):
    read = dict(readers())[name]
    missing = tmp_path / "nowhere" / "missing.file"
    with pytest.raises(FileNotFoundError, match=r"missing\.file: cannot open the .*not found"):
        read(missing)


@pytest.mark.parametrize("name", READERS)
def test_an_unreadable_file_is_a_permission_error_naming_it(name, unreadable):
    read = dict(readers())[name]
    with pytest.raises(PermissionError, match=f"{unreadable.name}: cannot open the .*[Pp]ermission denied"):
        read(unreadable)


@pytest.mark.parametrize("name", READERS)
def test_a_folder_where_a_file_belongs_is_a_value_error(name, tmp_path):
    read = dict(readers())[name]
    with pytest.raises(ValueError, match=f"{tmp_path.name}: cannot open the .*it is a folder, not a file"):
        read(tmp_path)


def test_writing_into_a_missing_folder_is_file_not_found(tmp_path, skeleton):
    for name, write in writers(skeleton):
        path = tmp_path / "no_such_folder" / f"{name}.out"
        with pytest.raises(FileNotFoundError, match=f"{name}.out: cannot write: the folder .*no_such_folder does not exist"):
            write(path)


def test_a_missing_audio_file_in_a_timeline_names_the_segment(tmp_path):
    with pytest.raises(FileNotFoundError, match='timeline: segment 2: audio file "gone.wav" not found'):
        ft.load_timeline(talk(audio="gone.wav"), base_dir=tmp_path)
    with pytest.raises(FileNotFoundError, match="segment 2: audio file"):
        ft.generate(talk(audio=str(tmp_path / "gone.wav")), model=DEFAULT_MODEL, steps=2)
    with pytest.raises(FileNotFoundError, match=r"nope\.ftm: cannot open the model file: not found"):
        ft.generate(talk(), model=tmp_path / "nope.ftm", steps=2)
