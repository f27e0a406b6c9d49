"""
FreeTalker native core (C++): SMPL-X kinematics, motion features, motion files, speech and text conditions
"""
from __future__ import annotations
import numpy
import os
import typing
__all__: list[str] = ['AUDIO_FEATURE_DIM', 'AUDIO_FEATURE_LAYOUT', 'BvhFile', 'BvhJoint', 'Canonicalization', 'ClipTokenizer', 'DEFAULT_GAMMA', 'DEFAULT_SPEECH_GUIDANCE', 'DEFAULT_SPEECH_SMOOTHING', 'DecodedMotion', 'FeatureConfig', 'FootPlantingConfig', 'GAMMA_MAX', 'GAMMA_MIN', 'MAX_TEXT_TOKENS', 'MODEL_FPS', 'MotionClip', 'Skeleton', 'SmplxModel', 'SmplxMotion', 'TextVocabulary', 'assets_dir', 'audio_feature_config', 'audio_features', 'axis_angle_from_quat', 'bvh_world_positions', 'canonicalize', 'clip_clean_text', 'decode_audio', 'decode_features', 'default_model_path', 'detect_onsets', 'detect_up_axis', 'encode_features', 'encode_humanml3d', 'feature_layout', 'forward_kinematics', 'load_motion', 'load_timeline', 'matrix_from_quat', 'normalize_text', 'plan_timeline', 'plant_feet', 'quat_from_axis_angle', 'quat_from_rot6d', 'read_bvh', 'read_npy', 'read_npz', 'read_smplx_npz', 'recover_from_ric', 'resample', 'resample_audio', 'rot6d_from_quat', 'slerp', 'smplx_clip_from_bvh', 'stem_word', 'to_y_up', 'tokenize', 'track_pitch', 'transform_world', 'write_bvh', 'write_npy', 'write_npz', 'write_smplx_bvh', 'write_smplx_npz']
class Skeleton:
    """
    Joint names, parents and rest joint positions (metres, Y up, facing +Z)
    """
    names: list[str]
    parents: list[int]
    @staticmethod
    def from_json_file(path: str | os.PathLike) -> Skeleton:
        ...
    @staticmethod
    def smplx_neutral() -> Skeleton:
        """
        the bundled SMPL-X neutral skeleton (55 joints)
        """
    def __init__(self) -> None:
        ...
    def __repr__(self) -> str:
        ...
    def index_of(self, name: str) -> int:
        ...
    def offset(self, joint: int) -> numpy.ndarray[tuple[typing.Literal[3], typing.Literal[1]], numpy.dtype[numpy.float64]]:
        """
        rest offset from the parent joint
        """
    def validate(self) -> None:
        ...
    @property
    def num_joints(self) -> int:
        ...
    @property
    def rest(self) -> numpy.ndarray[tuple[M, N], numpy.dtype[numpy.float64]]:
        """
        J×3 rest joint positions
        """
    @rest.setter
    def rest(self, arg0: numpy.ndarray[tuple[M, N], numpy.dtype[numpy.float64]]) -> None:
        ...
class SmplxModel:
    """
    A user's own SMPL-X model file (.npz), for body shapes
    """
    @staticmethod
    def load(npz_path: str | os.PathLike) -> SmplxModel:
        ...
    def rest_joints(self, betas: list[float] = []) -> numpy.ndarray[tuple[M, N], numpy.dtype[numpy.float64]]:
        ...
    def skeleton(self, betas: list[float] = []) -> Skeleton:
        ...
    @property
    def num_betas(self) -> int:
        ...
    @property
    def parents(self) -> list[int]:
        ...
class MotionClip:
    """
    Local joint rotations (frames, joints, 4) as (w, x, y, z) and SMPL-X root translation (frames, 3) at a frame rate
    """
    fps: float
    rotations: numpy.ndarray[typing.Any, numpy.dtype[numpy.float64]]
    translation: numpy.ndarray[typing.Any, numpy.dtype[numpy.float64]]
    @typing.overload
    def __init__(self, frames: int, joints: int = 55, fps: float = 20.0) -> None:
        """
        identity pose, zero translation
        """
    @typing.overload
    def __init__(self, rotations: numpy.ndarray[typing.Any, numpy.dtype[numpy.float64]], translation: numpy.ndarray[typing.Any, numpy.dtype[numpy.float64]], fps: float) -> None:
        ...
    def __repr__(self) -> str:
        ...
    def validate(self) -> None:
        ...
    @property
    def duration(self) -> float:
        ...
    @property
    def frames(self) -> int:
        ...
    @property
    def joints(self) -> int:
        ...
class FeatureConfig:
    contact_threshold: float
    heading_smoothing_sigma: float
    def __init__(self) -> None:
        ...
class Canonicalization:
    """
    world → canonical: p' = facing · (p − shift)
    """
    facing: numpy.ndarray[tuple[typing.Literal[4], typing.Literal[1]], numpy.dtype[numpy.float64]]
    shift: numpy.ndarray[tuple[typing.Literal[3], typing.Literal[1]], numpy.dtype[numpy.float64]]
    def __init__(self) -> None:
        ...
    def apply(self, point: numpy.ndarray[tuple[typing.Literal[3], typing.Literal[1]], numpy.dtype[numpy.float64]]) -> numpy.ndarray[tuple[typing.Literal[3], typing.Literal[1]], numpy.dtype[numpy.float64]]:
        ...
class DecodedMotion:
    @property
    def clip(self) -> MotionClip:
        ...
    @property
    def positions(self) -> numpy.ndarray[typing.Any, numpy.dtype[numpy.float64]]:
        ...
class FootPlantingConfig:
    """
    When a foot counts as planted (motion/foot_planting.h)
    """
    def __init__(self) -> None:
        ...
    @property
    def contact_height(self) -> float:
        """
        m above the joint's rest height over the floor
        """
    @contact_height.setter
    def contact_height(self, arg0: float) -> None:
        ...
    @property
    def max_slip_speed(self) -> float:
        """
        m/s: faster is a swinging foot
        """
    @max_slip_speed.setter
    def max_slip_speed(self, arg0: float) -> None:
        ...
    @property
    def smoothing_frames(self) -> float:
        """
        σ of the Gaussian over the corrections
        """
    @smoothing_frames.setter
    def smoothing_frames(self, arg0: float) -> None:
        ...
class SmplxMotion:
    """
    An AMASS/BEAT2-style SMPL-X motion: clip, betas, gender
    """
    betas: list[float]
    clip: MotionClip
    gender: str
    def __init__(self) -> None:
        ...
class BvhJoint:
    @property
    def channel_offset(self) -> int:
        ...
    @property
    def channels(self) -> list[str]:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def offset(self) -> numpy.ndarray[tuple[typing.Literal[3], typing.Literal[1]], numpy.dtype[numpy.float64]]:
        ...
    @property
    def parent(self) -> int:
        ...
class BvhFile:
    """
    A parsed BVH: joints in file order, frame time, motion (frames × channels)
    """
    def index_of(self, name: str) -> int:
        ...
    @property
    def frame_time(self) -> float:
        ...
    @property
    def joints(self) -> list[BvhJoint]:
        ...
    @property
    def motion(self) -> numpy.ndarray[typing.Any, numpy.dtype[numpy.float64]]:
        ...
    @property
    def names(self) -> list[str]:
        ...
    @property
    def num_frames(self) -> int:
        ...
class TextVocabulary:
    """
    The builtin text encoder's vocabulary (stored in a model file's manifest)
    """
    @staticmethod
    def build(captions: list[str], min_count: int = 1, hash_buckets: int = 1024) -> TextVocabulary:
        ...
    @staticmethod
    def from_json(json_text: str) -> TextVocabulary:
        """
        From the JSON text of a model manifest's text_encoder.vocabulary
        """
    def __contains__(self, arg0: str) -> bool:
        ...
    def __init__(self) -> None:
        ...
    def __len__(self) -> int:
        ...
    def encode(self, prompt: str) -> list[int]:
        ...
    def to_json(self) -> str:
        ...
    def unknown_words(self, prompt: str) -> list[str]:
        """
        The prompt's words whose stem was never seen in training (the add-on shows them)
        """
    @property
    def hash_buckets(self) -> int:
        ...
    @property
    def words(self) -> list[str]:
        ...
class ClipTokenizer:
    """
    CLIP's byte-level BPE tokenizer (for the clip text encoder)
    """
    @staticmethod
    def load(path: str | os.PathLike) -> ClipTokenizer:
        """
        From bpe_simple_vocab_16e6.txt(.gz)
        """
    def decode(self, ids: list[int]) -> str:
        ...
    def encode(self, text: str) -> list[int]:
        ...
    def tokenize(self, text: str, max_tokens: int = 20, context_length: int = 77) -> tuple:
        """
        (ids, truncated): [sot] + at most max_tokens BPE ids + [eot], zero-padded
        """
    @property
    def eot(self) -> int:
        ...
    @property
    def sot(self) -> int:
        ...
    @property
    def vocab_size(self) -> int:
        ...
def assets_dir() -> str:
    """
    folder of the bundled assets (FREETALKER_ASSETS overrides it)
    """
def audio_feature_config(overrides: typing.Any = None) -> dict:
    """
    The audio feature settings (defaults, or validated overrides) as a dict
    """
def audio_features(source: typing.Any, sample_rate: int = 16000, config: typing.Any = None, progress: typing.Any = None) -> numpy.ndarray[typing.Any, numpy.dtype[numpy.float32]]:
    """
    Speech → float32 [ceil(seconds × 20), 1133] features (DESIGN §6). `source` is an audio file path or a 1-D
    array of mono samples at `sample_rate`. `progress(fraction)` is called from the worker (GIL released).
    """
def axis_angle_from_quat(quat: numpy.ndarray[typing.Any, numpy.dtype[numpy.float64]]) -> numpy.ndarray[typing.Any, numpy.dtype[numpy.float64]]:
    """
    (..., 4) quaternions (w, x, y, z) → (..., 3) axis-angle
    """
def bvh_world_positions(bvh: BvhFile) -> numpy.ndarray[typing.Any, numpy.dtype[numpy.float64]]:
    """
    (frames, joints, 3) in the file's units
    """
def canonicalize(skeleton: Skeleton, clip: MotionClip, canonicalization: Canonicalization) -> MotionClip:
    ...
def clip_clean_text(text: str) -> str:
    """
    CLIP's text cleaning (ftfy subset, html, lower)
    """
def decode_audio(path: str | os.PathLike, target_rate: int = 16000, max_seconds: float = 3600.0) -> tuple:
    """
    Decode an audio file (WAV/FLAC/OGG/AIFF…) to mono float32 at target_rate (0 = the file's rate).
    Returns (samples, info). Raises FileNotFoundError / PermissionError for a missing or unreadable file,
    ValueError naming the file for empty, damaged, non-finite or over-long audio.
    """
def decode_features(skeleton: Skeleton, features: numpy.ndarray[typing.Any, numpy.dtype[numpy.float64]], fps: float = 20.0) -> DecodedMotion:
    """
    (rows, 659) → DecodedMotion(clip, positions (rows, 55, 3)) in the canonical frame
    """
def default_model_path() -> str:
    """
    the model generate() reads when none is named: assets/models/default.ftm, else tiny-random.ftm
    """
def detect_onsets(samples: typing.Any, sample_rate: int = 16000, config: typing.Any = None) -> numpy.ndarray[typing.Any, numpy.dtype[numpy.float64]]:
    """
    Onset times in seconds (aubio)
    """
def detect_up_axis(skeleton: Skeleton, clip: MotionClip) -> str:
    """
    'Y' or 'Z': the axis the head sits above the pelvis along
    """
def encode_features(skeleton: Skeleton, clip: MotionClip, config: FeatureConfig = ...) -> tuple:
    """
    Clip (55 joints, Y up) → ((frames−1, 659) features, Canonicalization)
    """
def encode_humanml3d(positions: numpy.ndarray[typing.Any, numpy.dtype[numpy.float64]], feet_threshold: float = 0.002) -> numpy.ndarray[typing.Any, numpy.dtype[numpy.float64]]:
    """
    HumanML3D's 263-d vectors from (frames, 22, 3) joints, quirks included → (frames−1, 263)
    """
def forward_kinematics(skeleton: Skeleton, clip: MotionClip, return_global_rotations: bool = False) -> typing.Any:
    """
    World joint positions (frames, joints, 3); with return_global_rotations also (frames, joints, 4)
    """
def load_motion(path: str | os.PathLike, up: str = 'auto', skeleton: Skeleton = None) -> MotionClip:
    """
    A SMPL-X motion from .npz (AMASS/BEAT2) or a SMPL-X .bvh, moved into Y up. `up` is the file's up axis:
    'auto' detects it by forward kinematics, or pass 'y'/'z'. Raises ValueError naming the file
    (FileNotFoundError / PermissionError when it is missing or may not be read).
    """
def load_timeline(timeline: typing.Any, base_dir: str | os.PathLike = '') -> typing.Any:
    """
    Validate a timeline (a path to its JSON, or the dict itself; relative audio paths resolve against the
    JSON's folder or base_dir) and return it normalised: seconds, absolute audio paths, every key.
    Raises ValueError naming the segment and field at fault (FileNotFoundError for a missing file).
    """
def matrix_from_quat(quat: numpy.ndarray[typing.Any, numpy.dtype[numpy.float64]]) -> numpy.ndarray[typing.Any, numpy.dtype[numpy.float64]]:
    """
    (..., 4) quaternions → (..., 3, 3) rotation matrices
    """
def normalize_text(text: str) -> str:
    """
    The builtin encoder's text normaliser
    """
def plan_timeline(timeline: typing.Any, base_dir: str | os.PathLike = '', max_frames: int = 180) -> dict:
    """
    How a timeline becomes model clips (20 fps): clips (start, length, segment, padded), notes on what
    was merged or padded, and the active segment per frame. The add-on shows the notes before generating.
    """
def plant_feet(skeleton: Skeleton, features: numpy.ndarray[typing.Any, numpy.dtype[numpy.float64]], fps: float = 20.0, config: FootPlantingConfig = ...) -> tuple:
    """
    De-normalised (rows, 659) features → (the same with planted feet: only the ground velocity changes,
    dict(steps, planted_steps, mean_slip_mm)). What generate() does with foot_planting=True.
    """
def quat_from_axis_angle(axis_angle: numpy.ndarray[typing.Any, numpy.dtype[numpy.float64]]) -> numpy.ndarray[typing.Any, numpy.dtype[numpy.float64]]:
    """
    (..., 3) axis-angle → (..., 4) quaternions (w, x, y, z)
    """
def quat_from_rot6d(rot6d: numpy.ndarray[typing.Any, numpy.dtype[numpy.float64]]) -> numpy.ndarray[typing.Any, numpy.dtype[numpy.float64]]:
    """
    (..., 6) 6D rotations → (..., 4) quaternions, by Gram–Schmidt
    """
def read_bvh(path: str | os.PathLike) -> BvhFile:
    ...
def read_npy(path: str | os.PathLike) -> typing.Any:
    """
    Read a .npy file (the native reader; numpy dtypes kept)
    """
def read_npz(path: str | os.PathLike) -> dict:
    """
    Read every member of a .npz into a dict of numpy arrays (unicode scalars become str)
    """
def read_smplx_npz(path: str | os.PathLike) -> SmplxMotion:
    """
    poses T×165 axis-angle, trans, betas, mocap_frame_rate, gender → SmplxMotion (file's own up axis)
    """
def recover_from_ric(features: numpy.ndarray[typing.Any, numpy.dtype[numpy.float64]], joints: int = 22) -> numpy.ndarray[typing.Any, numpy.dtype[numpy.float64]]:
    """
    HumanML3D's recover_from_ric: (rows, dims) → (rows, joints, 3)
    """
def resample(clip: MotionClip, fps: float) -> MotionClip:
    """
    Resample to `fps` by slerp (rotations) and linear interpolation (translation)
    """
def resample_audio(samples: numpy.ndarray[typing.Any, numpy.dtype[numpy.float32]], from_rate: int, to_rate: int) -> numpy.ndarray[typing.Any, numpy.dtype[numpy.float32]]:
    """
    High-quality (libsoxr) resampling of mono samples
    """
def rot6d_from_quat(quat: numpy.ndarray[typing.Any, numpy.dtype[numpy.float64]]) -> numpy.ndarray[typing.Any, numpy.dtype[numpy.float64]]:
    """
    (..., 4) quaternions → (..., 6) first two matrix columns (M00, M10, M20, M01, M11, M21)
    """
def slerp(a: numpy.ndarray[typing.Any, numpy.dtype[numpy.float64]], b: numpy.ndarray[typing.Any, numpy.dtype[numpy.float64]], t: float) -> numpy.ndarray[typing.Any, numpy.dtype[numpy.float64]]:
    """
    Shortest-arc spherical interpolation of (..., 4) quaternions
    """
def smplx_clip_from_bvh(bvh: BvhFile, skeleton: Skeleton) -> MotionClip:
    """
    A BVH on SMPL-X joint names → MotionClip
    """
def stem_word(word: str) -> str:
    """
    The builtin encoder's light English stemmer
    """
def to_y_up(skeleton: Skeleton, clip: MotionClip, up: str) -> MotionClip:
    """
    Move a clip recorded with `up` as its up axis into Y up
    """
def tokenize(text: str) -> list[str]:
    """
    normalize + split + stem (at most MAX_TEXT_TOKENS)
    """
def track_pitch(samples: typing.Any, sample_rate: int = 16000, config: typing.Any = None) -> dict:
    """
    100 Hz pitch track: dict(time, f0_hz (0 = unvoiced), confidence)
    """
def transform_world(skeleton: Skeleton, clip: MotionClip, rotation: numpy.ndarray[typing.Any, numpy.dtype[numpy.float64]], shift: numpy.ndarray[typing.Any, numpy.dtype[numpy.float64]]) -> MotionClip:
    """
    p' = rotation · (p − shift) for the whole body (rotation as (w, x, y, z))
    """
def write_bvh(path: str | os.PathLike, bvh: BvhFile) -> None:
    ...
def write_npy(path: str | os.PathLike, array: typing.Any) -> None:
    ...
def write_npz(path: str | os.PathLike, members: dict, compress: bool = True) -> None:
    ...
def write_smplx_bvh(path: str | os.PathLike, skeleton: Skeleton, clip: MotionClip, order: str = 'ZXY') -> None:
    """
    Write a SMPL-X clip as BVH (metres, Y up, SMPL-X joint names)
    """
def write_smplx_npz(path: str | os.PathLike, motion: SmplxMotion) -> None:
    ...
AUDIO_FEATURE_DIM: int = 1133
AUDIO_FEATURE_LAYOUT: dict = {'mfcc': (0, 40), 'log_mel': (40, 104), 'energy': 104, 'delta_energy': 105, 'pitch': 106, 'delta_pitch': 107, 'wavlm': (108, 1132), 'onset': 1132}
DEFAULT_GAMMA: float = 2.5
DEFAULT_SPEECH_GUIDANCE: float = 3.0
DEFAULT_SPEECH_SMOOTHING: float = 1.6
GAMMA_MAX: float = 10.0
GAMMA_MIN: float = 0.0
MAX_TEXT_TOKENS: int = 64
MODEL_FPS: int = 20
class feature_layout:
    """
    Column ranges of the 659-d representation
    """
    __all__: list[str] = ['CONTACTS', 'DIM', 'RIC', 'ROOT_HEIGHT', 'ROOT_VELOCITY', 'ROOT_YAW_VELOCITY', 'ROTATIONS', 'VELOCITIES']
    M = typing.TypeVar("M", bound=int)
    N = typing.TypeVar("N", bound=int)
    CONTACTS: int = 655
    DIM: int = 659
    RIC: int = 4
    ROOT_HEIGHT: int = 3
    ROOT_VELOCITY: int = 1
    ROOT_YAW_VELOCITY: int = 0
    ROTATIONS: int = 166
    VELOCITIES: int = 490
