"""Writes the numpy-made fixtures read by tests/native/io/test_npy.cc and test_smplx_npz.cc, and the
seed corpus of native/fuzz/fuzz_npy.cc. Run with a Python that has numpy (made with numpy 1.24.2):

    /usr/bin/python3 tests/data/npy/make_fixtures.py

The tests hard-code the values below, so change both together.
"""
import io
import os
import struct
import zipfile
import zlib

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
CORPUS = os.path.join(HERE, "..", "..", "fuzz_corpus", "npy")


def save(name, array, version=None, allow_pickle=False):
    with open(os.path.join(HERE, name), "wb") as f:
        if version is None:
            np.save(f, array, allow_pickle=allow_pickle)
        else:
            np.lib.format.write_array(f, array, version=version, allow_pickle=allow_pickle)


# Byte orders and header versions numpy can produce.
save("big_endian_f8.npy", np.array([1.5, -2.25, 1e300], dtype=">f8"))
save("big_endian_i4.npy", np.array([[-1, 2], [2147483647, -2147483648]], dtype=">i4"))
save("big_endian_u2.npy", np.array([1, 65535, 258], dtype=">u2"))
save("big_endian_unicode.npy", np.array("héllo", dtype=">U5"))
save("version2.npy", np.arange(6, dtype="<f4").reshape(2, 3), version=(2, 0))
save("version3.npy", np.arange(6, dtype="<i8").reshape(3, 2), version=(3, 0))
# Text: a unicode array, non-ASCII and astral characters, a byte string (AMASS-style gender).
save("unicode_array.npy", np.array(["ab", "cde"]))
save("unicode_symbols.npy", np.array("日本 ✓ 🎉"))
save("bytes_gender.npy", np.array(b"female"))
save("bool.npy", np.array([True, False, True]))
save("scalar_f8.npy", np.array(0.125))
# Fortran order (read transposed into C order), also with a big-endian dtype and with text.
save("fortran_order.npy", np.asfortranarray(np.arange(6.0).reshape(2, 3)))
save("fortran_3d_be_f4.npy", np.asfortranarray(np.arange(24, dtype=">f4").reshape(2, 3, 4)))
save("fortran_unicode.npy", np.asfortranarray(np.array([["a", "bc"], ["def", "g"]])))
# Unsupported layouts.
save("object.npy", np.array([{"a": 1}, None], dtype=object), allow_pickle=True)

# Every integer type at its limits, in a stored and in a deflated archive.
limits = {}
for code in ["i1", "i2", "i4", "i8", "u1", "u2", "u4", "u8"]:
    info = np.iinfo(code)
    limits[code] = np.array([info.min, 0, 7, info.max], dtype="<" + code)
limits["f4"] = np.array([0.1, -3.5, np.inf], dtype="<f4")
np.savez(os.path.join(HERE, "dtypes_stored.npz"), **limits)
np.savez_compressed(os.path.join(HERE, "dtypes_deflated.npz"), **limits)

# An AMASS-style SMPL+H clip: 52 joints (156 columns), 'mocap_framerate' spelling, byte gender.
rng = np.random.default_rng(7)
np.savez(os.path.join(HERE, "amass_smplh.npz"),
         poses=rng.normal(0.0, 0.4, size=(4, 156)), trans=rng.normal(0.0, 1.0, size=(4, 3)),
         betas=np.arange(16, dtype=np.float64) / 10, mocap_framerate=np.array(120.0),
         gender=np.array(b"female"))

# An archive whose member is not an npy file.
with zipfile.ZipFile(os.path.join(HERE, "not_npy_member.npz"), "w") as z:
    z.writestr("poses.npy", b"this is not an npy file")



def zip64_archive(payload, declared_size):
    """A one-member deflated zip whose zip64 extra field declares `declared_size` bytes."""
    compressor = zlib.compressobj(9, zlib.DEFLATED, -15)
    data = compressor.compress(payload) + compressor.flush()
    crc, name = zlib.crc32(payload), b"a.npy"
    extra = struct.pack("<HHQQ", 1, 16, declared_size, len(data))
    local = struct.pack("<IHHHHHIIIHH", 0x04034B50, 45, 0, 8, 0, 0x21, crc, 0xFFFFFFFF, 0xFFFFFFFF,
                        len(name), len(extra)) + name + extra + data
    central = struct.pack("<IHHHHHHIIIHHHHHII", 0x02014B50, 45, 45, 0, 8, 0, 0x21, crc, 0xFFFFFFFF,
                          0xFFFFFFFF, len(name), len(extra), 0, 0, 0, 0, 0) + name + extra
    end = struct.pack("<IHHHHIIH", 0x06054B50, 0, 0, 1, 1, len(central), len(local), 0)
    return local + central + end


# Zip-bomb guards: a member claiming 5 GiB, and one that inflates past the 100 bytes it declares.
four_zeros = io.BytesIO()
np.save(four_zeros, np.zeros(4))
for name, declared in [("zip64_claims_5gib.npz", 5 << 30), ("understated_size.npz", 100)]:
    with open(os.path.join(HERE, name), "wb") as f:
        f.write(zip64_archive(four_zeros.getvalue(), declared))

# Fuzz seeds: small valid files of several dtypes, an npz, and a few broken ones.
os.makedirs(CORPUS, exist_ok=True)
def seed(name, data):
    with open(os.path.join(CORPUS, name), "wb") as f:
        f.write(data)
def npy_bytes(array, **kw):
    b = io.BytesIO()
    np.lib.format.write_array(b, array, **kw)
    return b.getvalue()
seed("f4_2d.npy", npy_bytes(np.arange(6, dtype="<f4").reshape(2, 3)))
seed("f8_be.npy", npy_bytes(np.array([1.5, -2.0], dtype=">f8")))
seed("i2_v2.npy", npy_bytes(np.array([-3, 4], dtype="<i2"), version=(2, 0)))
seed("u8.npy", npy_bytes(np.array([0, 2**64 - 1], dtype="<u8")))
seed("bool.npy", npy_bytes(np.array([True, False])))
seed("unicode.npy", npy_bytes(np.array("nëutral")))
seed("bytes.npy", npy_bytes(np.array(b"male")))
b = io.BytesIO()
np.savez_compressed(b, poses=np.zeros((2, 6), dtype=np.float32), gender=np.array("neutral"))
seed("small_deflated.npz", b.getvalue())
b = io.BytesIO()
np.savez(b, trans=np.ones((1, 3)), rate=np.array(30, dtype=np.int32))
seed("small_stored.npz", b.getvalue())
seed("zip64_member.npz", zip64_archive(four_zeros.getvalue(), len(four_zeros.getvalue())))
seed("bad_magic.npy", b"\x93NUMPZ\x01\x00" + npy_bytes(np.zeros(2))[8:])
seed("truncated_data.npy", npy_bytes(np.zeros(8))[:-5])
def raw_npy(header, payload=b""):
    header = header + " " * (63 - (10 + len(header)) % 64) + "\n"
    return b"\x93NUMPY\x01\x00" + len(header).to_bytes(2, "little") + header.encode() + payload
seed("huge_shape.npy", raw_npy("{'descr': '<f8', 'fortran_order': False, 'shape': (1000000000000, 1000000000000), }", b"\0" * 16))
seed("fortran.npy", npy_bytes(np.asfortranarray(np.zeros((2, 2)))))
seed("object.npy", npy_bytes(np.array([None], dtype=object), allow_pickle=True))
