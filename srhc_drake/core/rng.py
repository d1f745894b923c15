"""Counter-based random streams: one xoshiro256** generator per path, seeded from (seed, index).

Each path of a study has its own generator, xoshiro256** (Blackman & Vigna 2018) on four uint64
words, seeded by splitmix64 (Steele, Lea & Flood 2014) from mix(seed) XOR mix(path index), so a
path's numbers depend only on (seed, path index): the same whatever the batch size, the offset of
the first path or the number of threads. Uniforms in (0, 1) take 53 random bits plus half an ulp
(never 0 or 1); normals come from the 256-layer ziggurat (Marsaglia & Tsang 2000) in the 52-bit
form of NumPy's legacy generator, one 64-bit draw in ~99 % of the calls.

The generator state is a uint64 array; ``*_at(st, o)`` use the four words ``st[o : o + 4]`` (the
lane kernel keeps several generators in one array), the plain forms ``st[0 : 4]``. All are numba
kernels (:func:`srhc_drake.core.jit.kernel`, inlined into their callers) for the batch engine, the
baselines and tests; :func:`uniform_stream` and :func:`normal_stream` return the first k numbers of
a path's stream as arrays.
"""

from __future__ import annotations

import math

import numpy as np

from srhc_drake.core.jit import kernel

__all__ = [
    "seed_state",
    "seed_state_at",
    "next_u64_at",
    "uniform",
    "uniform_at",
    "normal",
    "normal_at",
    "normals",
    "uniform_stream",
    "normal_stream",
]

_U64 = np.uint64
_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)
_S30 = np.uint64(30)
_S27 = np.uint64(27)
_S31 = np.uint64(31)
_S11 = np.uint64(11)
_S17 = np.uint64(17)
_R7 = np.uint64(7)
_R45 = np.uint64(45)
_K5 = np.uint64(5)
_K9 = np.uint64(9)
_S64 = np.uint64(64)
_INV53 = 1.0 / 9007199254740992.0  # 2^-53


@kernel(inline=True)
def mix64(z):
    """The splitmix64 finaliser (Steele, Lea, Flood 2014) of a uint64."""
    z = (z ^ (z >> _S30)) * _MIX1
    z = (z ^ (z >> _S27)) * _MIX2
    return z ^ (z >> _S31)


@kernel(inline=True)
def rotl(x, k):
    return (x << k) | (x >> (_S64 - k))


@kernel(inline=True)
def seed_state_at(seed, path, st, o):
    """xoshiro256** state of one path in st[o : o + 4]: splitmix64 stream keyed by mix(seed) and
    the path index."""
    key = mix64(seed + _GOLDEN) ^ mix64(path * _MIX2 + _MIX1)
    z = key
    for j in range(4):
        z = z + _GOLDEN
        st[o + j] = mix64(z)


@kernel
def seed_state(seed, path, st):
    """:func:`seed_state_at` into st[0 : 4]."""
    seed_state_at(seed, path, st, 0)


@kernel(inline=True)
def next_u64_at(st, o):
    """xoshiro256** (Blackman & Vigna 2018) on the state st[o : o + 4]."""
    s0 = st[o]
    s1 = st[o + 1]
    s2 = st[o + 2]
    s3 = st[o + 3]
    result = rotl(s1 * _K5, _R7) * _K9
    t = s1 << _S17
    s2 ^= s0
    s3 ^= s1
    s1 ^= s2
    s0 ^= s3
    s2 ^= t
    s3 = rotl(s3, _R45)
    st[o] = s0
    st[o + 1] = s1
    st[o + 2] = s2
    st[o + 3] = s3
    return result


@kernel(inline=True)
def uniform_at(st, o):
    """A uniform number in (0, 1): 53 random bits plus half an ulp (never 0 or 1)."""
    return (float(next_u64_at(st, o) >> _S11) + 0.5) * _INV53


@kernel(inline=True)
def uniform(st):
    """:func:`uniform_at` of the generator st[0 : 4]."""
    return uniform_at(st, 0)


def _ziggurat_tables(layers: int = 256) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Tables of the 256-layer ziggurat for N(0, 1) (Marsaglia & Tsang 2000, r = 3.6541528853610088,
    v = 4.92867323399e-3) in the 52-bit form used by NumPy's legacy generator."""
    m1 = 2.0**52
    dn = 3.6541528853610088
    tn = dn
    vn = 4.92867323399e-3
    ki = np.zeros(layers, dtype=np.uint64)
    wi = np.zeros(layers)
    fi = np.zeros(layers)
    q = vn / math.exp(-0.5 * dn * dn)
    ki[0] = np.uint64(int((dn / q) * m1))
    ki[1] = np.uint64(0)
    wi[0] = q / m1
    wi[layers - 1] = dn / m1
    fi[0] = 1.0
    fi[layers - 1] = math.exp(-0.5 * dn * dn)
    for i in range(layers - 2, 0, -1):
        dn = math.sqrt(-2.0 * math.log(vn / dn + math.exp(-0.5 * dn * dn)))
        ki[i + 1] = np.uint64(int((dn / tn) * m1))
        tn = dn
        fi[i] = math.exp(-0.5 * dn * dn)
        wi[i] = dn / m1
    return ki, wi, fi


_ZIG_K, _ZIG_W, _ZIG_F = _ziggurat_tables()
_ZIG_R = 3.6541528853610088
_ZIG_INV_R = 1.0 / _ZIG_R
_MASK8 = np.uint64(0xFF)
_MASK52 = np.uint64(0x000FFFFFFFFFFFFF)
_S8 = np.uint64(8)
_S1 = np.uint64(1)
_ONE = np.uint64(1)


@kernel(inline=True)
def normal_at(st, o):
    """One N(0, 1) sample from the generator st[o : o + 4] by the ziggurat method (Marsaglia &
    Tsang 2000): one 64-bit draw (8 bits layer, 1 bit sign, 52 bits abscissa) in ~99 % of the
    calls; exact wedge and tail rejection otherwise."""
    while True:
        r = next_u64_at(st, o)
        idx = r & _MASK8
        r = r >> _S8
        sign = r & _ONE
        rabs = (r >> _S1) & _MASK52
        x = float(rabs) * _ZIG_W[idx]
        if sign == _ONE:
            x = -x
        if rabs < _ZIG_K[idx]:
            return x
        if idx == 0:
            while True:
                xx = -_ZIG_INV_R * math.log(uniform_at(st, o))
                yy = -math.log(uniform_at(st, o))
                if yy + yy > xx * xx:
                    return -(_ZIG_R + xx) if ((rabs >> _S8) & _ONE) == _ONE else _ZIG_R + xx
        else:
            fl = _ZIG_F[idx - 1]
            fh = _ZIG_F[idx]
            if (fl - fh) * uniform_at(st, o) + fh < math.exp(-0.5 * x * x):
                return x


@kernel(inline=True)
def normal(st):
    """:func:`normal_at` of the generator st[0 : 4]."""
    return normal_at(st, 0)


@kernel(inline=True)
def normals(st, out):
    """Fill ``out`` with independent N(0, 1) samples (:func:`normal`)."""
    for j in range(out.shape[0]):
        out[j] = normal(st)


@kernel
def uniform_stream(seed, path, k):
    """First k uniforms of a path's stream (for tests of the generator)."""
    st = np.empty(4, dtype=np.uint64)
    seed_state(seed, path, st)
    out = np.empty(k)
    for j in range(k):
        out[j] = uniform(st)
    return out


@kernel
def normal_stream(seed, path, k):
    st = np.empty(4, dtype=np.uint64)
    seed_state(seed, path, st)
    out = np.empty(k)
    normals(st, out)
    return out
