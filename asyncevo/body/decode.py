"""Genome -> :class:`~asyncevo.body.plan.BodyPlan`: query the CPPN, repair the chassis, place organs.

Pipeline (deterministic; 1-2 ms per genome on one core):

1. **Material.** The CPPN is queried at the centre of every cell of the 11x11x11 grid in one
   vectorised pass; coordinates are normalised by 5.5 (``x_n = x / 5.5``), so the grid's outer faces
   lie at +-1 and every query point (cell centre or face centre) is inside [-1, 1]. A cell is
   chassis material when the ``material`` output is > ``MATERIAL_THRESHOLD`` (0).
2. **Repair.** Force the base ring filled (bottom layer z = -5, the 24 cells with
   ``max(|x|, |y|) == 3`` just around the head column); empty the head column (``|x|, |y| <= 2``, all
   z); keep the 26-connected component containing the ring; remove overhangs bottom-up (a voxel above
   the bottom layer stays only if one of the 3x3 cells right below it is still filled); keep the
   component containing the ring once more, because removing an overhang can cut a bridge (it cannot
   create a new overhang: a supporting voxel is always 26-adjacent to what it supports).
3. **Sites.** Every +-x / +-y face of a voxel whose neighbour cell along the normal is empty or
   outside the grid and not in the head column.
4. **Organs.** The CPPN is queried at each site's *face centre* (cell + normal / 2, normalised as
   above), so two faces of one voxel can differ: an organ is proposed where ``organ`` > ``ORGAN_THRESHOLD``
   (0), its kind is the argmax of the outputs ``wheel, sensor, leg, caster`` (first wins ties), its roll
   is ``clip(roll, -1, 1) * 30 degrees``.
5. **Collisions and limits.** A proposal is dropped when its envelope (``geometry.ORGAN_SPECS``, the
   bounding box of the rolled rectangle, see :meth:`Organ.envelope`) overlaps a skeleton voxel or the
   head box with positive volume (touching is allowed). The rest are taken greedily in order of
   decreasing ``organ`` output (ties: site order, i.e. normal +x, -x, +y, -y then cell index): a
   proposal is kept unless it overlaps an organ kept before it, it would be a fifth leg, and the
   greedy pass stops at 8 organs. ``BodyPlan.organs`` lists them in that priority order.

Equal ``organ`` outputs are common, not a float accident: when the network reads x (or y) only through
the distance input, mirror-image faces get the same output. The tie rule holds because the CPPN sums
each point on its own (``cppn_sums = "ordered"``, see :mod:`asyncevo.body.cppn`); with ``"blas"`` (the
decoder as recorded before issue 23) the outputs of mirror-image faces could differ in the last bit,
which ranked them by their place in the batch instead.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from asyncevo.body.cppn import CompiledCPPN, compile_cppn
from asyncevo.body.genome import OUTPUT_NAMES, Genome
from asyncevo.body.geometry import (
    GRID,
    HALF,
    HEAD_CENTRE,
    HEAD_COLUMN,
    HEAD_SIZE,
    MAX_LEGS,
    MAX_ORGANS,
    MAX_ROLL,
    ORGAN_KINDS,
    ORGAN_SPECS,
    VOXEL_SIZE,
)
from asyncevo.body.plan import BodyPlan, Organ

MATERIAL_THRESHOLD = 0.0
ORGAN_THRESHOLD = 0.0
COORD_SCALE = HALF + 0.5  # grid units -> normalised CPPN coordinates
SITE_NORMALS = ((1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0))
_OVERLAP_EPS = 1e-9  # metres: boxes closer than this to touching do not collide
_OUT = {name: i for i, name in enumerate(OUTPUT_NAMES)}
_FACE_OUTPUTS = (_OUT["organ"], *(_OUT[kind] for kind in ORGAN_KINDS), _OUT["roll"])  # what the faces need

_COORDS = np.arange(-HALF, HALF + 1)
_CELLS = np.stack(np.meshgrid(_COORDS, _COORDS, _COORDS, indexing="ij"), axis=-1).reshape(-1, 3)  # C order = voxels order
_CELL_POINTS = _CELLS / COORD_SCALE
_STRUCTURE = np.ones((3, 3, 3), dtype=bool)


def _head_column_mask() -> np.ndarray:
    mask = np.zeros((GRID, GRID, GRID), dtype=bool)
    lo, hi = HALF - HEAD_COLUMN, HALF + HEAD_COLUMN + 1
    mask[lo:hi, lo:hi, :] = True
    return mask


def _base_ring_mask() -> np.ndarray:
    ring = np.zeros((GRID, GRID, GRID), dtype=bool)
    r = HEAD_COLUMN + 1
    lo, hi = HALF - r, HALF + r + 1
    ring[lo:hi, lo:hi, 0] = True
    ring[lo + 1 : hi - 1, lo + 1 : hi - 1, 0] = False
    return ring


HEAD_COLUMN_MASK = _head_column_mask()
BASE_RING_MASK = _base_ring_mask()
_RING_SEED = tuple(int(i[0]) for i in np.nonzero(BASE_RING_MASK))
_SPEC_TABLE = np.array([[ORGAN_SPECS[k].reach, ORGAN_SPECS[k].half_width, ORGAN_SPECS[k].half_height] for k in ORGAN_KINDS])
_HEAD_LO = np.array(HEAD_CENTRE) - np.array(HEAD_SIZE) / 2
_HEAD_HI = np.array(HEAD_CENTRE) + np.array(HEAD_SIZE) / 2


def _shift_from(mask: np.ndarray, normal: tuple[int, int, int]) -> np.ndarray:
    """``out[c] = mask[c + normal]``, False where ``c + normal`` is outside the grid."""
    out = np.zeros_like(mask)
    src = [slice(None)] * 3
    dst = [slice(None)] * 3
    for axis, step in enumerate(normal):
        if step == 1:
            src[axis], dst[axis] = slice(1, None), slice(None, -1)
        elif step == -1:
            src[axis], dst[axis] = slice(None, -1), slice(1, None)
    out[tuple(dst)] = mask[tuple(src)]
    return out


_NEIGHBOUR_OFF_HEAD = np.stack([~_shift_from(HEAD_COLUMN_MASK, n) for n in SITE_NORMALS])  # per normal: the neighbour is not head column
_SITE_NORMALS = np.array(SITE_NORMALS)


def _keep_base_component(voxels: np.ndarray) -> np.ndarray:
    labels, _ = ndimage.label(voxels, structure=_STRUCTURE)
    return labels == labels[_RING_SEED]


_LAYER = GRID * GRID  # cells of one z layer; as a bit set, cell (x, y) is bit x * GRID + y
_LAYER_ALL = (1 << _LAYER) - 1
_NOT_Y_FIRST = sum(1 << (x * GRID) for x in range(GRID)) ^ _LAYER_ALL  # every cell but y = 0
_NOT_Y_LAST = sum(1 << (x * GRID + GRID - 1) for x in range(GRID)) ^ _LAYER_ALL  # every cell but y = GRID - 1
_LAYER_BYTES = (_LAYER + 7) // 8


def _remove_overhangs(voxels: np.ndarray) -> np.ndarray:
    """Bottom-up, a voxel above the bottom layer stays only if one of the 3x3 cells right below it is
    still filled. Each z layer is a bit set (a Python int): the 3x3 dilation of the layer below is six
    shifts and masks instead of a dozen numpy calls on 11x11 arrays."""
    layers = np.packbits(voxels.transpose(2, 0, 1).reshape(GRID, _LAYER), axis=1, bitorder="little")
    bits = [int.from_bytes(row.tobytes(), "little") for row in layers]
    for z in range(1, GRID):
        below = bits[z - 1]
        if not below:
            bits[z:] = [0] * (GRID - z)
            break
        support = below | ((below << GRID) & _LAYER_ALL) | (below >> GRID)  # x - 1, x + 1
        grown = support | ((support << 1) & _NOT_Y_FIRST) | ((support >> 1) & _NOT_Y_LAST)  # y - 1, y + 1
        bits[z] &= grown
    packed = np.frombuffer(b"".join(b.to_bytes(_LAYER_BYTES, "little") for b in bits), dtype=np.uint8)
    cells = np.unpackbits(packed.reshape(GRID, _LAYER_BYTES), axis=1, count=_LAYER, bitorder="little").view(bool)
    return np.ascontiguousarray(cells.reshape(GRID, GRID, GRID).transpose(1, 2, 0))


def repair_chassis(material: np.ndarray) -> np.ndarray:
    """Step 2 of the pipeline on a bool (11, 11, 11) material array; returns a new array."""
    voxels = material | BASE_RING_MASK
    voxels &= ~HEAD_COLUMN_MASK
    voxels = _keep_base_component(voxels)
    voxels = _remove_overhangs(voxels)
    return _keep_base_component(voxels)


def surface_sites(voxels: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Organ sites of a chassis: ``cells`` (n, 3) grid coordinates and ``normals`` (n, 3), in site order."""
    padded = np.zeros((GRID + 2, GRID + 2, GRID), dtype=bool)  # empty cells around the grid in x and y
    padded[1:-1, 1:-1] = voxels
    exposed = np.empty((len(SITE_NORMALS), GRID, GRID, GRID), dtype=bool)
    for k, (dx, dy, _) in enumerate(SITE_NORMALS):
        np.less(padded[1 + dx : GRID + 1 + dx, 1 + dy : GRID + 1 + dy], voxels, out=exposed[k])  # filled, neighbour empty
    exposed &= _NEIGHBOUR_OFF_HEAD
    sites = np.flatnonzero(exposed)  # normal by normal, cells in index order: the site order
    return _CELLS[sites % GRID**3], _SITE_NORMALS[sites // GRID**3]


def envelope_boxes(positions: np.ndarray, normals: np.ndarray, kinds: np.ndarray, rolls: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Axis-aligned envelope boxes (lo, hi), metres, each (n, 3), of organs at face centres ``positions``."""
    reach, half_w, half_h = _SPEC_TABLE[kinds].T
    cos, sin = np.abs(np.cos(rolls)), np.abs(np.sin(rolls))
    across = half_w * cos + half_h * sin
    vertical = half_w * sin + half_h * cos
    along_x = normals[:, 0] != 0
    far = positions + normals * reach[:, None]
    lo = np.minimum(positions, far)
    hi = np.maximum(positions, far)
    lo[along_x, 1] -= across[along_x]
    hi[along_x, 1] += across[along_x]
    lo[~along_x, 0] -= across[~along_x]
    hi[~along_x, 0] += across[~along_x]
    lo[:, 2] -= vertical
    hi[:, 2] += vertical
    return lo, hi


def hits_voxels(voxels: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """For each box, whether it overlaps a filled voxel with positive volume (summed-area table)."""
    table = np.zeros((GRID + 1,) * 3, dtype=np.int32)
    table[1:, 1:, 1:] = voxels.cumsum(0).cumsum(1).cumsum(2)
    # voxel index i spans [i, i + 1] in u = metres / VOXEL_SIZE + HALF + 0.5
    eps = _OVERLAP_EPS / VOXEL_SIZE
    first = np.clip(np.floor(lo / VOXEL_SIZE + HALF + 0.5 + eps), 0, GRID).astype(np.intp)
    stop = np.clip(np.ceil(hi / VOXEL_SIZE + HALF + 0.5 - eps), 0, GRID).astype(np.intp)  # exclusive
    stop = np.maximum(stop, first)
    a, b = first.T, stop.T
    total = (
        table[b[0], b[1], b[2]]
        - table[a[0], b[1], b[2]]
        - table[b[0], a[1], b[2]]
        - table[b[0], b[1], a[2]]
        + table[a[0], a[1], b[2]]
        + table[a[0], b[1], a[2]]
        + table[b[0], a[1], a[2]]
        - table[a[0], a[1], a[2]]
    )
    return total > 0


def hits_head(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    return np.all((lo < _HEAD_HI - _OVERLAP_EPS) & (hi > _HEAD_LO + _OVERLAP_EPS), axis=1)


def place_organs(voxels: np.ndarray, cppn: CompiledCPPN, cppn_sums: str = "ordered") -> tuple[Organ, ...]:
    """Steps 3-5 of the pipeline: the organs of a repaired chassis, in priority order (``cppn_sums``:
    :data:`asyncevo.body.cppn.SUM_RULES`)."""
    cells, normals = surface_sites(voxels)
    if cells.shape[0] == 0:
        return ()
    faces = cells + 0.5 * normals  # grid units
    out = cppn.evaluate(faces / COORD_SCALE, cppn_sums, _FACE_OUTPUTS)  # rows: organ, the kinds, roll
    presence = out[0]
    proposed = np.flatnonzero(presence > ORGAN_THRESHOLD)
    if proposed.size == 0:
        return ()
    kinds = np.argmax(out[1 : 1 + len(ORGAN_KINDS)][:, proposed], axis=0)
    rolls = np.clip(out[-1, proposed], -1.0, 1.0) * MAX_ROLL
    positions = faces[proposed] * VOXEL_SIZE
    lo, hi = envelope_boxes(positions, normals[proposed], kinds, rolls)
    free = ~(hits_voxels(voxels, lo, hi) | hits_head(lo, hi))
    candidates = np.flatnonzero(free)
    order = candidates[np.argsort(-presence[proposed][candidates], kind="stable")]

    leg = ORGAN_KINDS.index("leg")
    lo_list, hi_list, kind_list = lo[order].tolist(), hi[order].tolist(), kinds[order].tolist()
    kept: list[int] = []  # positions in ``order``
    legs = 0
    for i, kind in enumerate(kind_list):
        if kind == leg and legs >= MAX_LEGS:
            continue
        a_lo, a_hi = lo_list[i], hi_list[i]
        if any(boxes_overlap(a_lo, a_hi, lo_list[j], hi_list[j]) for j in kept):
            continue
        kept.append(i)
        legs += kind == leg
        if len(kept) == MAX_ORGANS:
            break
    chosen = order[kept]
    site = proposed[chosen]
    return tuple(
        Organ(kind=ORGAN_KINDS[k], cell=tuple(c), normal=tuple(n), position=tuple(p), roll=r)
        for k, c, n, p, r in zip(
            kinds[chosen].tolist(),
            cells[site].tolist(),
            normals[site].tolist(),
            positions[chosen].tolist(),
            rolls[chosen].tolist(),
        )
    )


def boxes_overlap(a_lo: list[float], a_hi: list[float], b_lo: list[float], b_hi: list[float]) -> bool:
    e = _OVERLAP_EPS
    return (
        a_lo[0] < b_hi[0] - e
        and b_lo[0] < a_hi[0] - e
        and a_lo[1] < b_hi[1] - e
        and b_lo[1] < a_hi[1] - e
        and a_lo[2] < b_hi[2] - e
        and b_lo[2] < a_hi[2] - e
    )


def decode(genome: Genome, cppn_sums: str = "ordered") -> BodyPlan:
    """The body-plan a genome encodes (see the module docstring for every step); ``cppn_sums`` is the
    run's ``evolution.cppn_sums`` (:data:`asyncevo.body.cppn.SUM_RULES`)."""
    cppn = compile_cppn(genome)
    material = (cppn.evaluate(_CELL_POINTS, cppn_sums, (_OUT["material"],))[0] > MATERIAL_THRESHOLD).reshape(GRID, GRID, GRID)
    voxels = repair_chassis(material)
    return BodyPlan(voxels=voxels, organs=place_organs(voxels, cppn, cppn_sums))
