"""OSL's noise functions in numpy, one array lane per shading point.

A vectorised port of the noise that Open Shading Language (and so Cycles' OSL backend)
computes: ``src/include/OSL/oslnoise.h`` of OpenShadingLanguage (the ``perlin``
templates, ``HashScalar``/``HashVector`` and their periodic versions, ``CellNoise``,
``HashNoise``), with Bob Jenkins' lookup3 hash (``bjmix``/``bjfinal`` of
OpenImageIO ``hash.h``) done in wrapping ``np.uint32`` arithmetic. No Python loop runs
over points; loops run only over the 2..16 lattice corners.

Contract
- Domain: 1 to 4 float coordinates, each a Python float (uniform) or an array of shape
  ``(N,)`` (varying); they broadcast. A point ``p`` of shape ``(N, 3)`` or ``(3,)`` is
  passed as its components: ``snoise(*coords_of(p))`` or ``snoise(*coords_of(p, t))``
  for 4D noise.
- Range: ``vector=False`` gives a float per point (shape of the broadcast coordinates, a
  Python float when all are uniform); ``vector=True`` gives a triple (shape ``(..., 3)``).
- Names, as OSL's ``noise(name, ...)`` uses them (``osl_noise`` dispatches on them):

  | OSL name | here | meaning |
  |---|---|---|
  | ``"perlin"``, ``"snoise"`` | ``snoise`` / ``perlin`` | signed Perlin gradient noise, about [-1, 1] |
  | ``"uperlin"``, ``"noise"`` | ``noise`` / ``uperlin`` | ``0.5 * (snoise + 1)``, about [0, 1] |
  | ``"cell"``, ``"cellnoise"`` | ``cellnoise`` | hash of ``floor()`` of the coordinates, in [0, 1] |
  | ``"hash"``, ``"hashnoise"`` | ``hashnoise`` | hash of the float32 bit patterns, in [0, 1] |
  | ``pnoise``/``psnoise``/``pcellnoise`` | same names | periodic: lattice indices wrapped by ``max(1, floor(period))`` |

  OSL's default ``noise(p)`` is ``"uperlin"``. Simplex and Gabor noise are not ported.

The algorithm (as in oslnoise.h)
- hash: lookup3 with seed ``0xdeadbeef + (len << 2) + 13`` over the integer keys
  (``inthash`` for 1..5 keys: keys 1-3 go into a, b, c; with 4 or 5 keys a ``bjmix``
  comes first, then key 4 is added to a and key 5 to b; always a ``bjfinal``).
- Perlin: ``X = floor(x)``, ``f = x - X``, quintic fade ``f^3 (f (6 f - 15) + 10)``,
  gradients at the ``2^d`` lattice corners, multilinear interpolation, then the scale
  0.2500 (1D), 0.6616 (2D), 0.9820 (3D), 0.8344 (4D). Gradients from the low hash bits:
  1D ``+-(1 + (h & 7)) * x`` (sign from bit 3); 2D ``h & 7`` picks ``(+-1, +-2)`` or
  ``(+-2, +-1)``; 3D ``h & 15`` picks a cube-edge vector (Perlin's improved noise,
  with 12 and 14 repeating (1,1,0) and (-1,1,0)); 4D ``h & 31`` picks a hypercube edge.
- Vector Perlin: ONE hash per corner, its bytes 0, 1, 2 (``h & 0xFF``, ``h >> 8 & 0xFF``,
  ``h >> 16 & 0xFF``) drive the gradients of channels x, y, z.
- Vector cell/hash noise: three hashes with one extra key 0, 1, 2 appended.
- ``bits_to_01(h) = float32(h) * float32(1 / (2^32 - 1))``, computed in float32 here, so
  cell and hash noise are bit-exact with OSL (and can return exactly 1.0, as OSL does,
  when ``h >= 2^32 - 128``).

Precision: OSL computes Perlin noise in float32 (with its SIMD code's own operation
order); this module computes it in float64 from the same lattice hashes. For the same
float32 inputs the two agree to 1.1e-7 absolute (measured against Cycles 5.0 over all
1-4D float/vector, signed/unsigned/periodic variants; ``tests/test_reference_noise.py``
asserts 1e-5), and cell and hash noise agree bit for bit. Inputs that round to a different float32 than OSL
sees (e.g. ``P * k`` computed in float64) can move a value by ``|gradient| * 1e-7``, and
can change which cell a point within float32 rounding of an integer falls in (cell and
hash noise then differ wholesale, as they would for any two renderers).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "SCALES",
    "bits_to_01",
    "cellnoise",
    "coords_of",
    "hashnoise",
    "inthash",
    "noise",
    "osl_noise",
    "pcellnoise",
    "perlin",
    "pnoise",
    "psnoise",
    "snoise",
    "uperlin",
]

#: Perlin output scale per domain dimension (oslnoise.h ``scale1`` .. ``scale4``).
SCALES: dict[int, float] = {1: 0.2500, 2: 0.6616, 3: 0.9820, 4: 0.8344}

_U32 = np.uint32
_TO_01 = np.float32(1.0 / 4294967295.0)  # float(1 / (2^32 - 1)), as oslnoise.h rounds it

Array = NDArray[np.float64]
Result = float | Array


# -- lookup3 (Bob Jenkins), uint32 wrapping ------------------------------------------------


def _rotl(x: NDArray[np.uint32], k: int, out: NDArray[np.uint32],
          tmp: NDArray[np.uint32]) -> NDArray[np.uint32]:
    """``out = x rotated left by k`` (``tmp`` a scratch array of x's shape)."""
    np.left_shift(x, _U32(k), out=out)
    np.right_shift(x, _U32(32 - k), out=tmp)
    out |= tmp
    return out


# lookup3's mix and final as (target, op, source, rotation) steps: target op= source
# (rotated left when rotation > 0); in place on fresh uint32 arrays (wrapping).
_MIX = (("a", "-", "c", 0), ("a", "^", "c", 4), ("c", "+", "b", 0),
        ("b", "-", "a", 0), ("b", "^", "a", 6), ("a", "+", "c", 0),
        ("c", "-", "b", 0), ("c", "^", "b", 8), ("b", "+", "a", 0),
        ("a", "-", "c", 0), ("a", "^", "c", 16), ("c", "+", "b", 0),
        ("b", "-", "a", 0), ("b", "^", "a", 19), ("a", "+", "c", 0),
        ("c", "-", "b", 0), ("c", "^", "b", 4), ("b", "+", "a", 0))
_FINAL = (("c", "^", "b", 0), ("c", "-", "b", 14), ("a", "^", "c", 0),
          ("a", "-", "c", 11), ("b", "^", "a", 0), ("b", "-", "a", 25),
          ("c", "^", "b", 0), ("c", "-", "b", 16), ("a", "^", "c", 0),
          ("a", "-", "c", 4), ("b", "^", "a", 0), ("b", "-", "a", 14),
          ("c", "^", "b", 0), ("c", "-", "b", 24))
_OPS = {"-": np.subtract, "+": np.add, "^": np.bitwise_xor}


def _steps(regs: dict[str, NDArray[np.uint32]], steps: tuple) -> None:
    rot = np.empty_like(regs["a"])
    tmp = np.empty_like(rot)
    for target, op, source, k in steps:
        x = regs[target]
        _OPS[op](x, _rotl(regs[source], k, rot, tmp) if k else regs[source], out=x)


def _bjmix(
    a: NDArray[np.uint32], b: NDArray[np.uint32], c: NDArray[np.uint32]
) -> tuple[NDArray[np.uint32], NDArray[np.uint32], NDArray[np.uint32]]:
    """lookup3's ``mix``; changes ``a``, ``b``, ``c`` in place and returns them."""
    regs = {"a": a, "b": b, "c": c}
    _steps(regs, _MIX)
    return a, b, c


def _bjfinal(
    a: NDArray[np.uint32], b: NDArray[np.uint32], c: NDArray[np.uint32]
) -> NDArray[np.uint32]:
    """lookup3's ``final``; changes ``a``, ``b``, ``c`` in place and returns ``c``."""
    _steps({"a": a, "b": b, "c": c}, _FINAL)
    return c


def _as_u32(k: ArrayLike) -> NDArray[np.uint32]:
    """Integer keys to uint32 the way C's ``static_cast<unsigned int>`` does (mod 2^32)."""
    arr = np.asarray(k)
    if arr.dtype == np.uint32:
        return np.atleast_1d(arr)
    return np.atleast_1d((arr.astype(np.int64) & 0xFFFFFFFF).astype(np.uint32))


def inthash(*keys: ArrayLike) -> NDArray[np.uint32]:
    """OSL's ``inthash`` of 1 to 5 integer keys (arrays broadcast), as uint32 (>= 1-D)."""
    n = len(keys)
    if not 1 <= n <= 5:
        raise ValueError(f"inthash takes 1 to 5 keys, not {n}")
    ks = np.broadcast_arrays(*(_as_u32(k) for k in keys))
    start = _U32((0xDEADBEEF + (n << 2) + 13) & 0xFFFFFFFF)
    a = start + ks[0]  # fresh arrays: the mix and the final work in place
    b = start + ks[1] if n >= 2 else np.full_like(a, start)
    c = start + ks[2] if n >= 3 else np.full_like(a, start)
    if n >= 4:
        a, b, c = _bjmix(a, b, c)
        a += ks[3]
        if n == 5:
            b += ks[4]
    return _bjfinal(a, b, c)


def bits_to_01(bits: NDArray[np.uint32]) -> Array:
    """OSL's ``bits_to_01``: ``float32(bits) * float32(1/(2^32-1))``, as float64."""
    return (bits.astype(np.float32) * _TO_01).astype(np.float64)


# -- argument handling ---------------------------------------------------------------------


def coords_of(p: ArrayLike, t: ArrayLike | None = None) -> tuple[ArrayLike, ...]:
    """The float coordinates of a triple ``p`` (``(..., 3)``), plus ``t`` for 4D noise."""
    arr = np.asarray(p, dtype=np.float64)
    if arr.shape[-1:] != (3,):
        raise ValueError(f"a triple has a last axis of 3, not shape {arr.shape}")
    out: tuple[ArrayLike, ...] = (arr[..., 0], arr[..., 1], arr[..., 2])
    return out if t is None else (*out, t)


def _prepare(
    coords: Sequence[ArrayLike], periods: Sequence[ArrayLike] | None
) -> tuple[tuple[int, ...], list[Array], list[NDArray[np.int64]] | None]:
    d = len(coords)
    if not 1 <= d <= 4:
        raise ValueError(f"noise takes 1 to 4 coordinates, not {d}")
    if periods is not None and len(periods) != d:
        raise ValueError(f"{d} coordinates need {d} periods, not {len(periods)}")
    arrays = [np.asarray(c, dtype=np.float64) for c in coords]
    parr = [np.asarray(p, dtype=np.float64) for p in periods] if periods is not None else []
    shape = np.broadcast_shapes(*(a.shape for a in arrays), *(p.shape for p in parr))
    flat = [np.broadcast_to(a, shape).reshape(-1) for a in arrays]
    iper = None
    if periods is not None:
        # HashScalarPeriodic: m_p = ifloor(period), at least 1
        iper = [np.maximum(np.floor(np.broadcast_to(p, shape).reshape(-1).astype(np.float32)),
                           1.0).astype(np.int64) for p in parr]
    return shape, flat, iper


def _finish(values: Array, shape: tuple[int, ...], vector: bool) -> Result:
    out = values.reshape(shape + ((3,) if vector else ()))
    if not vector and out.ndim == 0:
        return float(out)
    return out


# -- Perlin --------------------------------------------------------------------------------


def _fade(t: Array) -> Array:
    return t * t * t * (t * (t * 6.0 - 15.0) + 10.0)


def _gradient_tables() -> dict[int, np.ndarray]:
    """Per domain dimension d, a ``(d, 2^k)`` table: row i is the coefficient (0, +-1 or,
    in 1D and 2D, +-2..8) of remainder component i in the gradient dot product for each
    masked hash value. The components OSL's ``grad`` picks and signs (Perlin's improved
    noise: 3D ``h & 15`` picks a cube-edge vector, 12 and 14 repeating (1,1,0) and
    (-1,1,0)) become these coefficients; a sum over them in component order is the same
    float sum as OSL's ``+-u +-v (+-s)`` (each term exact, the other terms 0)."""
    tables = {}
    h = np.arange(16)
    tables[1] = np.where(h & 8, -1.0, 1.0)[None, :] * (1.0 + (h & 7))[None, :]
    h = np.arange(8)
    lo = h < 4
    t2 = np.zeros((2, 8))
    su, sv = np.where(h & 1, -1.0, 1.0), np.where(h & 2, -2.0, 2.0)
    t2[0] = np.where(lo, su, sv)
    t2[1] = np.where(lo, sv, su)
    tables[2] = t2
    h = np.arange(16)
    t3 = np.zeros((3, 16))
    u = np.where(h < 8, 0, 1)
    v = np.where(h < 4, 1, np.where((h == 12) | (h == 14), 0, 2))
    t3[u, h] += np.where(h & 1, -1.0, 1.0)
    t3[v, h] += np.where(h & 2, -1.0, 1.0)
    tables[3] = t3
    h = np.arange(32)
    t4 = np.zeros((4, 32))
    t4[np.where(h < 24, 0, 1), h] += np.where(h & 1, -1.0, 1.0)
    t4[np.where(h < 16, 1, 2), h] += np.where(h & 2, -1.0, 1.0)
    t4[np.where(h < 8, 2, 3), h] += np.where(h & 4, -1.0, 1.0)
    tables[4] = t4
    return tables


_GRADIENTS = _gradient_tables()

#: The lattice box of :class:`_Lattice` is used while it has at most this many points
#: per lane.
BOX_LIMIT = 1.0

#: Lanes per block of Perlin noise: a block's temporaries stay in a core's cache (the
#: same values, computed lane by lane).
BLOCK = 16384


def _dot(rows: Sequence[Array], index: NDArray[np.intp], r: list[Array]) -> Array:
    """Perlin gradient dot product: ``sum_i rows[i][index] * r[i]`` in component order
    (``rows`` the coefficient tables of :func:`_gradient_tables`, or of a lattice box)."""
    out = rows[0].take(index)
    out *= r[0]
    tmp = np.empty_like(out)
    for row, x in zip(rows[1:], r[1:], strict=True):
        np.multiply(row.take(index, out=tmp), x, out=tmp)
        out += tmp
    return out


def _channel_bits(h: NDArray[np.uint32], channel: int | None) -> NDArray[np.uint32]:
    """The hash bits a gradient uses: all of ``h`` (float noise), or byte ``channel``
    (vector noise: one hash per corner, bytes 0, 1, 2 for x, y, z)."""
    return h if channel is None else (h >> _U32(8 * channel)) & _U32(0xFF)


def _gradient_index(h: NDArray[np.uint32], d: int, channel: int | None) -> NDArray[np.intp]:
    """The column of :data:`_GRADIENTS` ``[d]`` that each hash in ``h`` picks."""
    return (_channel_bits(h, channel) & _U32(_GRADIENTS[d].shape[1] - 1)).astype(np.intp)


def _coefficients(h: NDArray[np.uint32], d: int, channel: int | None) -> list[Array]:
    """Per component, the gradient coefficient of each hash in ``h``."""
    k = _gradient_index(h, d, channel)
    return [row.take(k) for row in _GRADIENTS[d]]


class _Lattice:
    """The gradients at the lattice corners of every lane, by corner.

    When the lanes' lattice keys fit in a small box (coherent shading points: far fewer
    distinct lattice points than lanes, at most :data:`BOX_LIMIT` per lane), each
    point of the box is hashed once and its gradient coefficients kept; a corner's
    coefficients are then a ``take`` by box index. Otherwise every corner's keys are
    hashed per lane. Both give the same hashes (``inthash`` is elementwise), the same
    coefficients and the same float operations, so the same bits."""

    def __init__(self, keys: list[tuple[NDArray[np.int64], NDArray[np.int64]]],
                 channels: list[int | None], box: bool | None, periodic: bool) -> None:
        self.keys, self.channels, self.d = keys, channels, len(keys)
        self.periodic = periodic  # else each axis's second key is the first + 1
        n = keys[0][0].shape[0]
        spans = self._spans() if box is not False else None
        size = math.prod(s for _, s in spans) if spans else 0
        self.box = spans is not None and (box or size <= BOX_LIMIT * n)
        if self.box:
            self._build(spans)

    def _spans(self) -> list[tuple[int, int]] | None:
        out = []
        for pair in self.keys:
            if pair[0].size == 0:
                return None
            lo = min(int(k.min()) for k in pair)
            out.append((lo, max(int(k.max()) for k in pair) - lo + 1))
        return out

    def _build(self, spans: list[tuple[int, int]]) -> None:
        strides = [math.prod(s for _, s in spans[a + 1:]) for a in range(self.d)]
        grid = np.meshgrid(*(np.arange(lo, lo + s, dtype=np.int64) for lo, s in spans),
                           indexing="ij")
        h = inthash(*(g.reshape(-1) for g in grid))
        self.rows = [_coefficients(h, self.d, ch) for ch in self.channels]
        self.offsets = [tuple(((k - lo) * stride).astype(np.intp) for k in pair)
                        for pair, (lo, _), stride in zip(self.keys, spans, strides,
                                                         strict=True)]
        self.strides = strides
        if not self.periodic:  # a corner's box index: corner 0's plus its strides
            self.base = sum((offs[0] for offs in self.offsets[1:]), self.offsets[0][0])

    def _box_index(self, corner: tuple[int, ...], lanes: slice) -> NDArray[np.intp]:
        if not self.periodic:
            step = sum(c * s for c, s in zip(corner, self.strides, strict=True))
            return self.base[lanes] + step if step else self.base[lanes]
        idx = self.offsets[0][corner[0]][lanes]
        for offs, c in zip(self.offsets[1:], corner[1:], strict=True):
            idx = idx + offs[c][lanes]
        return idx

    def dots(self, corner: tuple[int, ...], rem: list[Array], lanes: slice) -> list[Array]:
        """Per channel, the gradient at ``corner`` dotted with the remainder ``rem``, for
        the block ``lanes`` of the lanes."""
        if self.box:
            idx = self._box_index(corner, lanes)
            return [_dot(rows, idx, rem) for rows in self.rows]
        h = inthash(*(_as_u32(pair[c][lanes])
                      for pair, c in zip(self.keys, corner, strict=True)))
        table = _GRADIENTS[self.d]
        return [_dot(table, _gradient_index(h, self.d, ch), rem) for ch in self.channels]


def _corner_weights(weights: list[tuple[Array, Array]]) -> dict[tuple[int, ...], Array]:
    """Per lattice corner, the product of its fade weights in axis order (each prefix
    product computed once: the same float products as multiplying them in turn)."""
    level: dict[tuple[int, ...], Array] = {(0,): weights[0][0], (1,): weights[0][1]}
    for w in weights[1:]:
        level = {key + (c,): prod * w[c] for key, prod in level.items() for c in (0, 1)}
    return level


def _perlin(
    coords: Sequence[ArrayLike], periods: Sequence[ArrayLike] | None, vector: bool,
    *, box: bool | None = None,
) -> tuple[Array, tuple[int, ...]]:
    """Perlin noise of the lanes (``box``: force (True) or forbid (False) the lattice
    box of :class:`_Lattice`; None chooses by size), :data:`BLOCK` lanes at a time."""
    shape, xs, iper = _prepare(coords, periods)
    lattice = [np.floor(x) for x in xs]
    # per axis, per corner offset c (0 or 1): the lattice key (wrapped by the period)
    keys: list[tuple[NDArray[np.int64], NDArray[np.int64]]] = []
    for axis, fl in enumerate(lattice):
        i = fl.astype(np.int64)
        pair = (i, i + 1)
        if iper is not None:
            pair = tuple(np.mod(k, iper[axis]) for k in pair)  # imod: [0, p)
        keys.append(pair)
    grads = _Lattice(keys, [0, 1, 2] if vector else [None], box, iper is not None)
    n = xs[0].shape[0]
    out = np.empty((n, 3) if vector else (n,))
    for lo in range(0, n, BLOCK):
        lanes = slice(lo, min(lo + BLOCK, n))
        accs = _perlin_block([x[lanes] for x in xs], [fl[lanes] for fl in lattice],
                             grads, lanes)
        for k, acc in enumerate(accs):
            (out[lanes, k] if vector else out[lanes])[...] = acc
    return np.multiply(SCALES[len(xs)], out, out=out), shape


def _perlin_block(xs: list[Array], lattice: list[Array], grads: _Lattice,
                  lanes: slice) -> list[Array]:
    """The unscaled Perlin sums (one per channel) of a block of lanes: fade weights
    (1 - u or u) and remainders (f or f - 1) per axis and corner offset, and the
    corners' weighted gradients added in corner order."""
    frac = [x - fl for x, fl in zip(xs, lattice, strict=True)]
    weights = [(1.0 - u, u) for u in (_fade(f) for f in frac)]
    rems = [(f, f - 1) for f in frac]
    size = frac[0].shape[0]
    accs = [np.zeros(size) for _ in grads.channels]
    tmp = np.empty(size)
    for corner, weight in _corner_weights(weights).items():
        rem = [r[c] for r, c in zip(rems, corner, strict=True)]
        for acc, g in zip(accs, grads.dots(corner, rem, lanes), strict=True):
            acc += np.multiply(weight, g, out=tmp)
    return accs


def snoise(*coords: ArrayLike, vector: bool = False) -> Result:
    """Signed Perlin noise (OSL ``snoise``, ``noise("perlin", ...)``), about [-1, 1]."""
    values, shape = _perlin(coords, None, vector)
    return _finish(values, shape, vector)


def noise(*coords: ArrayLike, vector: bool = False) -> Result:
    """Unsigned Perlin noise (OSL ``noise``, ``noise("uperlin", ...)``): (snoise+1)/2."""
    values, shape = _perlin(coords, None, vector)
    return _finish(0.5 * (values + 1.0), shape, vector)


def psnoise(
    coords: Sequence[ArrayLike], periods: Sequence[ArrayLike], *, vector: bool = False
) -> Result:
    """Periodic signed Perlin noise (OSL ``psnoise``, ``pnoise("perlin", ...)``).

    The lattice index along each axis is taken modulo ``max(1, floor(period))``, so the
    result repeats with that (integer) period; a period below 1 acts as 1.
    """
    values, shape = _perlin(coords, periods, vector)
    return _finish(values, shape, vector)


def pnoise(
    coords: Sequence[ArrayLike], periods: Sequence[ArrayLike], *, vector: bool = False
) -> Result:
    """Periodic unsigned Perlin noise (OSL ``pnoise``): ``(psnoise + 1) / 2``."""
    values, shape = _perlin(coords, periods, vector)
    return _finish(0.5 * (values + 1.0), shape, vector)


perlin = snoise
uperlin = noise


# -- cell and hash noise -------------------------------------------------------------------


def _hash01(keys: list[NDArray[np.uint32]], shape: tuple[int, ...], vector: bool) -> Result:
    if vector:
        chans = [bits_to_01(inthash(*keys, np.full_like(keys[0], i))) for i in range(3)]
        return _finish(np.stack(chans, -1), shape, True)
    return _finish(bits_to_01(inthash(*keys)), shape, False)


def cellnoise(*coords: ArrayLike, vector: bool = False) -> Result:
    """OSL ``cellnoise``: constant on each unit cell ``floor(coords)``, values in [0, 1]."""
    shape, xs, _ = _prepare(coords, None)
    return _hash01([_as_u32(np.floor(x).astype(np.int64)) for x in xs], shape, vector)


def pcellnoise(
    coords: Sequence[ArrayLike], periods: Sequence[ArrayLike], *, vector: bool = False
) -> Result:
    """Periodic cell noise: each coordinate wrapped as OSL's ``PeriodicAdaptionOf`` does.

    ``p = max(1, floor(period))``; ``x - p * floor(x / p)`` in float32; then cellnoise.
    """
    shape, xs, _ = _prepare(coords, None)
    parr = [np.broadcast_to(np.asarray(p, dtype=np.float64), shape).reshape(-1)
            for p in periods]
    if len(parr) != len(xs):
        raise ValueError(f"{len(xs)} coordinates need {len(xs)} periods, not {len(parr)}")
    keys = []
    for x, p in zip(xs, parr, strict=True):
        p32 = np.maximum(np.floor(p.astype(np.float32)), np.float32(1.0))
        x32 = x.astype(np.float32)
        wrapped = x32 - p32 * np.floor(x32 / p32)
        keys.append(_as_u32(np.floor(wrapped).astype(np.int64)))
    return _hash01(keys, shape, vector)


def hashnoise(*coords: ArrayLike, vector: bool = False) -> Result:
    """OSL ``hashnoise``: a hash of each coordinate's float32 bit pattern, in [0, 1].

    Different for every float32 value (no ``floor``); the coordinates are rounded to
    float32 first, as they are in OSL.
    """
    shape, xs, _ = _prepare(coords, None)
    keys = [np.ascontiguousarray(x.astype(np.float32)).view(np.uint32) for x in xs]
    return _hash01(keys, shape, vector)


# -- OSL's generic noise("name", ...) ------------------------------------------------------

_SIGNED = ("perlin", "snoise")
_UNSIGNED = ("uperlin", "noise")
_CELL = ("cell", "cellnoise")
_HASH = ("hash", "hashnoise")


def osl_noise(
    name: str,
    coords: Sequence[ArrayLike],
    periods: Sequence[ArrayLike] | None = None,
    *,
    vector: bool = False,
) -> Result:
    """OSL's ``noise(name, ...)`` / ``pnoise(name, ...)`` by noise name.

    ``periods`` given selects the periodic variant (not available for ``"hash"``).
    Raises ``ValueError`` for a name OSL does not know or this module does not port
    (``"simplex"``, ``"usimplex"``, ``"gabor"``).
    """
    if name in _SIGNED:
        return snoise(*coords, vector=vector) if periods is None else psnoise(
            coords, periods, vector=vector)
    if name in _UNSIGNED:
        return noise(*coords, vector=vector) if periods is None else pnoise(
            coords, periods, vector=vector)
    if name in _CELL:
        return cellnoise(*coords, vector=vector) if periods is None else pcellnoise(
            coords, periods, vector=vector)
    if name in _HASH and periods is None:
        return hashnoise(*coords, vector=vector)
    raise ValueError(f"noise type {name!r} is not supported by the reference evaluator")
