"""Minimal triangle-mesh I/O: PLY (ASCII or binary little-endian) and OBJ, read and written without extra deps.

Every defect of a file (bad header, unknown type, truncated body, non-finite vertex, index out of range, no faces)
is refused with a one-line :class:`ConfigError` naming the file and the line (OBJ) or element row (PLY).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from ..errors import ConfigError

_PLY_TYPES = {"char": "i1", "uchar": "u1", "short": "i2", "ushort": "u2", "int": "i4", "uint": "u4",
              "float": "f4", "double": "f8", "int8": "i1", "uint8": "u1", "int16": "i2", "uint16": "u2",
              "int32": "i4", "uint32": "u4", "float32": "f4", "float64": "f8"}
_FACE_LISTS = ("vertex_indices", "vertex_index")


def read_mesh(path):
    """Read a triangle mesh. Returns (vertices [V, 3] float64 [m], faces [F, 3] int64, 0-based). Polygons are
    split into a fan of triangles.

    OBJ: ``v x y z`` lines and ``f`` lines of 1-based indices (``i``, ``i/t``, ``i//n``, ``i/t/n``); a negative
    index is relative, -1 being the last vertex defined before that line. PLY: ``ascii`` or
    ``binary_little_endian``; a ``vertex`` element with x, y, z and a ``face`` element with a
    ``vertex_indices`` list of 0-based indices."""
    path = Path(path)
    suf = path.suffix.lower()
    if suf == ".obj":
        return _read_obj(path)
    if suf != ".ply":
        raise ConfigError(f"{path}: unknown mesh type {suf!r}")
    return _read_ply(path)


def _read_obj(path):
    verts, tris, where = [], [], []
    try:
        text = path.read_text()
    except UnicodeDecodeError:
        raise ConfigError(f"{path}: not a text OBJ file") from None
    for ln, line in enumerate(text.splitlines(), start=1):
        p = line.split()
        if not p:
            continue
        if p[0] == "v":
            if len(p) < 4:
                raise ConfigError(f"{path}:{ln}: vertex needs 3 coordinates x y z, got {line.strip()!r}")
            try:
                xyz = [float(x) for x in p[1:4]]
            except ValueError:
                raise ConfigError(f"{path}:{ln}: bad vertex line {line.strip()!r}") from None
            if not np.all(np.isfinite(xyz)):
                raise ConfigError(f"{path}:{ln}: vertex coordinates must be finite, got {line.strip()!r}")
            verts.append(xyz)
        elif p[0] == "f":
            if len(p) < 4:
                raise ConfigError(f"{path}:{ln}: face needs at least 3 vertices, got {line.strip()!r}")
            idx = []
            for tok in p[1:]:
                try:
                    i = int(tok.split("/")[0])
                except ValueError:
                    raise ConfigError(f"{path}:{ln}: bad face line {line.strip()!r}") from None
                if i == 0:
                    raise ConfigError(f"{path}:{ln}: OBJ vertex index 0 is invalid (indices start at 1, "
                                      f"negative ones count back from the last vertex), in {line.strip()!r}")
                if i < 0:
                    if -i > len(verts):
                        raise ConfigError(f"{path}:{ln}: relative vertex index {i} reaches before the first "
                                          f"vertex ({len(verts)} defined so far), in {line.strip()!r}")
                    idx.append(len(verts) + i)
                else:
                    idx.append(i - 1)  # forward references are checked once all vertices are read
            for k in range(1, len(idx) - 1):
                tris.append([idx[0], idx[k], idx[k + 1]])
                where.append(ln)
    tris = np.array(tris, dtype=np.int64).reshape(-1, 3)
    if len(tris):
        bad = np.nonzero(tris.max(axis=1) >= len(verts))[0]
        if bad.size:
            ln = where[bad[0]]
            raise ConfigError(f"{path}:{ln}: vertex index {tris[bad[0]].max() + 1} out of range: the file has "
                              f"{len(verts)} vertices")
    if not verts:
        raise ConfigError(f"{path}: no vertices ('v' lines)")
    if not len(tris):
        raise ConfigError(f"{path}: no faces ('f' lines)")
    return np.array(verts, dtype=np.float64), tris


def _parse_ply_header(path, header):
    """[(name, count, props)] with props [(kind, dtype or (count dtype, item dtype), name)]; and the format."""
    if not header or header[0].strip() != "ply":
        raise ConfigError(f"{path}: not a PLY file (first line must be 'ply')")
    fmt = None
    elements = []
    for ln, h in enumerate(header[1:], start=2):
        p = h.split()
        if not p or p[0] in ("comment", "obj_info"):
            continue
        if p[0] == "format":
            if len(p) != 3:
                raise ConfigError(f"{path}: header line {ln}: expected 'format <type> 1.0', got {h.strip()!r}")
            fmt = p[1]
        elif p[0] == "element":
            if len(p) != 3:
                raise ConfigError(f"{path}: header line {ln}: expected 'element <name> <count>', got {h.strip()!r}")
            try:
                count = int(p[2])
            except ValueError:
                count = -1
            if count < 0:
                raise ConfigError(f"{path}: header line {ln}: element {p[1]!r} count must be an integer >= 0, "
                                  f"got {p[2]!r}")
            elements.append((p[1], count, []))
        elif p[0] == "property":
            if not elements:
                raise ConfigError(f"{path}: header line {ln}: property before any element: {h.strip()!r}")
            if len(p) >= 2 and p[1] == "list":
                if len(p) != 5:
                    raise ConfigError(f"{path}: header line {ln}: expected 'property list <count type> <item "
                                      f"type> <name>', got {h.strip()!r}")
                for t in p[2:4]:
                    if t not in _PLY_TYPES:
                        raise ConfigError(f"{path}: header line {ln}: unknown PLY property type {t!r}, expected "
                                          f"one of {sorted(_PLY_TYPES)}")
                if _PLY_TYPES[p[2]][0] == "f":
                    raise ConfigError(f"{path}: header line {ln}: list count type must be an integer type, "
                                      f"got {p[2]!r}")
                elements[-1][2].append(("list", (_PLY_TYPES[p[2]], _PLY_TYPES[p[3]]), p[4]))
            else:
                if len(p) != 3:
                    raise ConfigError(f"{path}: header line {ln}: expected 'property <type> <name>', "
                                      f"got {h.strip()!r}")
                if p[1] not in _PLY_TYPES:
                    raise ConfigError(f"{path}: header line {ln}: unknown PLY property type {p[1]!r}, expected "
                                      f"one of {sorted(_PLY_TYPES)}")
                elements[-1][2].append(("scalar", _PLY_TYPES[p[1]], p[2]))
        else:
            raise ConfigError(f"{path}: header line {ln}: unknown PLY header line {h.strip()!r}")
    if fmt is None:
        raise ConfigError(f"{path}: PLY header has no 'format' line")
    return fmt, elements


def _read_ply(path):
    raw = path.read_bytes()
    m = re.search(rb"(?:^|\n)end_header[ \t\r]*(?:\n|$)", raw)
    if not raw.startswith(b"ply") or m is None:
        raise ConfigError(f"{path}: not a PLY file (needs a 'ply' first line and an 'end_header' line)")
    header = raw[:m.start()].decode("ascii", "replace").splitlines()
    body = raw[m.end():]
    fmt, elements = _parse_ply_header(path, header)
    for name, _, props in elements:
        names = [q[2] for q in props]
        if len(set(names)) != len(names):
            raise ConfigError(f"{path}: PLY element {name!r} has repeated property names {names}")
    if fmt == "ascii":
        data = _ply_ascii_body(path, body, elements)
    elif fmt == "binary_little_endian":
        data = _ply_binary_body(path, body, elements, "<")
    else:
        raise ConfigError(f"{path}: unsupported PLY format {fmt!r} (ascii or binary_little_endian)")
    return _ply_mesh(path, elements, data)


def _ply_ascii_body(path, body, elements):
    """{element name: {property name: array [count] (scalar) or list of lists}} from an ASCII body."""
    try:
        tokens = body.decode("ascii").split()
    except UnicodeDecodeError:
        raise ConfigError(f"{path}: ASCII PLY body has non-ASCII bytes") from None
    pos = 0
    out = {}
    for name, count, props in elements:
        if all(k == "scalar" for k, _, _ in props):
            n = count * len(props)
            if pos + n > len(tokens):
                raise ConfigError(f"{path}: truncated PLY body: element {name!r} needs {count} rows of "
                                  f"{len(props)} values, the file ends in row {(len(tokens) - pos) // len(props)}")
            try:
                arr = np.array(tokens[pos:pos + n], dtype=float).reshape(count, len(props))
            except ValueError:
                row = next(r for r in range(count) if not _all_numbers(tokens[pos + r * len(props):
                                                                              pos + (r + 1) * len(props)]))
                raise ConfigError(f"{path}: PLY element {name!r} row {row}: expected numbers, got "
                                  f"{' '.join(tokens[pos + row * len(props):pos + (row + 1) * len(props)])!r}") \
                    from None
            pos += n
            out[name] = {q[2]: arr[:, j] for j, q in enumerate(props)}
            continue
        cols = {q[2]: [] for q in props}
        for row in range(count):
            for kind, _, pname in props:
                if kind == "scalar":
                    vals, pos = _ascii_take(path, tokens, pos, 1, name, row)
                    cols[pname].append(vals[0])
                else:
                    nv, pos = _ascii_take(path, tokens, pos, 1, name, row)
                    if nv[0] != int(nv[0]) or nv[0] < 0:
                        raise ConfigError(f"{path}: PLY element {name!r} row {row}: list length must be an "
                                          f"integer >= 0, got {nv[0]:g}")
                    vals, pos = _ascii_take(path, tokens, pos, int(nv[0]), name, row)
                    cols[pname].append(vals)
        out[name] = {k: (np.array(v) if props[j][0] == "scalar" else v) for j, (k, v) in enumerate(cols.items())}
    return out


def _all_numbers(toks):
    try:
        [float(t) for t in toks]
    except ValueError:
        return False
    return True


def _ascii_take(path, tokens, pos, n, name, row):
    if pos + n > len(tokens):
        raise ConfigError(f"{path}: truncated PLY body: the file ends in element {name!r} row {row}")
    try:
        return [float(t) for t in tokens[pos:pos + n]], pos + n
    except ValueError:
        raise ConfigError(f"{path}: PLY element {name!r} row {row}: expected numbers, got "
                          f"{' '.join(tokens[pos:pos + n])!r}") from None


def _ply_binary_body(path, body, elements, order):
    """Same as :func:`_ply_ascii_body` for a binary body of byte order ``order`` ('<')."""
    off = 0
    out = {}
    for name, count, props in elements:
        if all(k == "scalar" for k, _, _ in props):
            dt = np.dtype([(q[2], order + q[1]) for q in props])
            if off + dt.itemsize * count > len(body):
                raise ConfigError(f"{path}: truncated PLY body: element {name!r} needs {count} rows of "
                                  f"{dt.itemsize} bytes, the file ends in row {(len(body) - off) // dt.itemsize}")
            arr = np.frombuffer(body, dt, count, off)
            off += dt.itemsize * count
            out[name] = {q[2]: arr[q[2]] for q in props}
            continue
        if len(props) == 1 and count > 0:  # fast path: one list whose rows all have the same length
            ct, it = (np.dtype(order + t) for t in props[0][1])
            if off + ct.itemsize <= len(body):
                n0 = int(np.frombuffer(body, ct, 1, off)[0])
                dt = np.dtype([("n", ct), ("i", it, (n0,))])
                if off + dt.itemsize * count <= len(body):
                    rec = np.frombuffer(body, dt, count, off)
                    if np.all(rec["n"] == n0):
                        out[name] = {props[0][2]: rec["i"].reshape(count, n0)}
                        off += dt.itemsize * count
                        continue
        cols = {q[2]: [] for q in props}
        for row in range(count):
            for kind, t, pname in props:
                if kind == "scalar":
                    vals, off = _binary_take(path, body, off, np.dtype(order + t), 1, name, row)
                    cols[pname].append(vals[0])
                else:
                    ct, it = (np.dtype(order + s) for s in t)
                    nv, off = _binary_take(path, body, off, ct, 1, name, row)
                    if nv[0] < 0:
                        raise ConfigError(f"{path}: PLY element {name!r} row {row}: list length must be >= 0, "
                                          f"got {nv[0]}")
                    vals, off = _binary_take(path, body, off, it, int(nv[0]), name, row)
                    cols[pname].append(vals.tolist())
        out[name] = {k: (np.array(v) if props[j][0] == "scalar" else v) for j, (k, v) in enumerate(cols.items())}
    return out


def _binary_take(path, body, off, dt, n, name, row):
    if off + dt.itemsize * n > len(body):
        raise ConfigError(f"{path}: truncated PLY body: the file ends in element {name!r} row {row}")
    return np.frombuffer(body, dt, n, off), off + dt.itemsize * n


def _ply_mesh(path, elements, data):
    if "vertex" not in data:
        raise ConfigError(f"{path}: PLY has no vertex element")
    vp = data["vertex"]
    kinds = {q[2]: q[0] for name, _, props in elements if name == "vertex" for q in props}
    missing = [c for c in "xyz" if c not in vp or kinds[c] != "scalar"]
    if missing:
        raise ConfigError(f"{path}: PLY vertex element needs 3 coordinates x, y, z; missing {missing}, got "
                          f"{list(vp)}")
    verts = np.stack([np.asarray(vp[c], dtype=np.float64) for c in "xyz"], axis=1)
    if len(verts) == 0:
        raise ConfigError(f"{path}: PLY has no vertices")
    bad = np.nonzero(~np.all(np.isfinite(verts), axis=1))[0]
    if bad.size:
        raise ConfigError(f"{path}: PLY element 'vertex' row {bad[0]}: coordinates must be finite, got "
                          f"{verts[bad[0]].tolist()}")
    if "face" not in data:
        raise ConfigError(f"{path}: PLY has no face element")
    fp = data["face"]
    fprops = next(props for name, _, props in elements if name == "face")
    lists = [q for q in fprops if q[0] == "list"]
    lst = next((q for q in lists if q[2] in _FACE_LISTS), lists[0] if len(lists) == 1 else None)
    if lst is None:
        raise ConfigError(f"{path}: PLY face element needs a 'vertex_indices' list property, got "
                          f"{[q[2] for q in fprops]}")
    if lst[1][1][0] == "f":
        raise ConfigError(f"{path}: PLY face list {lst[2]!r} must have an integer item type")
    faces = fp[lst[2]]
    if len(faces) == 0:
        raise ConfigError(f"{path}: PLY has no faces")
    nv = len(verts)
    tris, where = [], []
    if isinstance(faces, np.ndarray):  # all rows the same length (binary fast path)
        rows = np.asarray(faces, dtype=np.int64)
        if rows.shape[1] < 3:
            raise ConfigError(f"{path}: PLY element 'face' row 0: a face needs at least 3 vertices, got "
                              f"{rows.shape[1]}")
        badr = np.nonzero((rows < 0).any(axis=1) | (rows >= nv).any(axis=1))[0]
        if badr.size:
            _bad_index(path, int(badr[0]), rows[badr[0]].tolist(), nv)
        k = np.arange(1, rows.shape[1] - 1)
        tris = np.stack([np.repeat(rows[:, :1], k.size, axis=1), rows[:, k], rows[:, k + 1]], axis=2)
        return verts, tris.reshape(-1, 3)
    for row, fc in enumerate(faces):
        if len(fc) < 3:
            raise ConfigError(f"{path}: PLY element 'face' row {row}: a face needs at least 3 vertices, got "
                              f"{len(fc)}")
        if any(i != int(i) for i in fc):
            raise ConfigError(f"{path}: PLY element 'face' row {row}: vertex indices must be integers, got "
                              f"{[float(i) for i in fc]}")
        if min(fc) < 0 or max(fc) >= nv:
            _bad_index(path, row, fc, nv)
        fc = [int(i) for i in fc]
        for k in range(1, len(fc) - 1):
            tris.append([fc[0], fc[k], fc[k + 1]])
    return verts, np.asarray(tris, dtype=np.int64).reshape(-1, 3)


def _bad_index(path, row, fc, nv):
    i = next(i for i in fc if i < 0 or i >= nv)
    raise ConfigError(f"{path}: PLY element 'face' row {row}: vertex index {int(i) if i == int(i) else i} out of "
                      f"range [0, {nv}) (PLY indices are 0-based; negative ones are invalid)")


def read_hull_mesh(path):
    """:func:`read_mesh` of the ship's hull file: an unreadable file is a one-line ConfigError naming
    ``ship.hull_mesh`` (the key every hull consumer -- Sionna, PO, BEM -- reads it from)."""
    try:
        return read_mesh(path)
    except OSError as e:
        raise ConfigError(f"ship.hull_mesh: {path}: {e.strerror or e}") from None


def write_ply(path, vertices, faces, normals=None):
    """Write a binary little-endian PLY (float32 x, y, z [, nx, ny, nz]; uchar/int face lists), as Mitsuba reads.
    ``vertices`` [V, 3] [m], ``faces`` [F, 3] 0-based, ``normals`` [V, 3] [-]."""
    v = np.asarray(vertices, dtype="<f4")
    f = np.asarray(faces, dtype="<i4")
    props = "property float x\nproperty float y\nproperty float z\n"
    if normals is not None:
        props += "property float nx\nproperty float ny\nproperty float nz\n"
        v = np.concatenate([v, np.asarray(normals, dtype="<f4")], axis=1)
    head = (f"ply\nformat binary_little_endian 1.0\nelement vertex {len(v)}\n{props}"
            f"element face {len(f)}\nproperty list uchar int vertex_indices\nend_header\n")
    rec = np.zeros(len(f), dtype=[("n", "u1"), ("i", "<i4", (3,))])
    rec["n"] = 3
    rec["i"] = f
    Path(path).write_bytes(head.encode("ascii") + v.tobytes() + rec.tobytes())


def check_hull(path, vertices, faces, *, max_extent=1000.0, min_extent=1.0):
    """Check a hull mesh for the surface models (PO shadowing, waterline): returns (vertices, faces, notes).

    Refused with a one-line :class:`ConfigError` naming ``path``: an extent outside [``min_extent``,
    ``max_extent``] m (a mesh in millimetres or kilometres: the file must be in metres), faces whose orientation
    disagrees with a neighbour's (an edge used twice in the same direction: inverted faces), or a closed mesh
    with inward normals (negative enclosed volume). ``notes`` (one-line warnings naming the file): degenerate
    faces (zero area, dropped) and a mesh that is not closed (edges not shared by exactly two faces: shadowing
    and the waterline are then only as good as the surface given)."""
    v = np.asarray(vertices, float)
    f = np.asarray(faces, np.int64)
    notes = []
    ext = float(np.max(v.max(axis=0) - v.min(axis=0))) if len(v) else 0.0
    if not (min_extent <= ext <= max_extent):
        hint = "millimetres?" if ext > max_extent else "kilometres?"
        raise ConfigError(f"{path}: the hull is {ext:.4g} m long, outside [{min_extent:g}, {max_extent:g}] m: "
                          f"the mesh must be in metres ({hint})")
    cr = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    area2 = np.linalg.norm(cr, axis=1)
    degen = area2 <= 1e-12 * ext * ext
    if degen.any():
        notes.append(f"{path}: {int(degen.sum())} degenerate face(s) (zero area) ignored, the first is face "
                     f"{int(np.argmax(degen))}")
        f, cr = f[~degen], cr[~degen]
    if not len(f):
        raise ConfigError(f"{path}: every face is degenerate (zero area)")
    e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    face_of = np.tile(np.arange(len(f)), 3)
    key = np.sort(e, axis=1)
    _, inv, cnt = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    inv = inv.ravel()
    # an edge met twice in the same direction: the two faces disagree on which side is out
    _, dcnt = np.unique(e, axis=0, return_counts=True)
    if np.any(dcnt > 1):
        de, di, dc = np.unique(e, axis=0, return_index=True, return_counts=True)
        bad = di[dc > 1][0]
        raise ConfigError(f"{path}: inverted face(s): face {int(face_of[bad])} and a neighbour run their shared edge "
                          f"{e[bad].tolist()} in the same direction (inconsistent orientation); give every face "
                          "counter-clockwise seen from outside")
    closed = bool(np.all(cnt == 2))
    if not closed:
        notes.append(f"{path}: the mesh is not closed ({int(np.count_nonzero(cnt != 2))} edge(s) not shared by "
                     "exactly two faces): self-shadowing and the waterline use the surface as given")
    else:
        vol = float(np.einsum("fi,fi->", v[f[:, 0]], cr)) / 6.0
        if vol < 0:
            raise ConfigError(f"{path}: inverted faces: the normals point inwards (enclosed volume {vol:.4g} m^3 "
                              "< 0); give every face counter-clockwise seen from outside")
    return v, f, notes


#: most vertices or faces a mesh file may declare (checked from its header before it is read): 10 million
#: triangles are ~0.5 GB in a ray tracer, far more than a ship needs at any radar wavelength
MAX_MESH_ELEMENTS = 10_000_000


def mesh_counts(path):
    """(vertices, faces) a mesh file declares, found without reading its body into memory: a PLY's header counts
    (a binary body shorter than they need is refused as truncated), an OBJ's ``v`` and ``f`` lines (streamed).
    One-line ConfigError naming the file for an unreadable or malformed file."""
    path = Path(path)
    suf = path.suffix.lower()
    try:
        size = path.stat().st_size
        if suf == ".obj":
            nv = nf = 0
            with path.open("rb") as fh:
                for line in fh:
                    if line.startswith(b"v "):
                        nv += 1
                    elif line.startswith(b"f "):
                        nf += 1
            return nv, nf
        if suf != ".ply":
            raise ConfigError(f"{path}: unknown mesh type {suf!r}")
        with path.open("rb") as fh:
            head = fh.read(65536)
    except OSError as e:
        raise ConfigError(f"{path}: cannot read the mesh ({e.strerror or e})") from None
    m = re.search(rb"(?:^|\n)end_header[ \t\r]*(?:\n|$)", head)
    if not head.startswith(b"ply") or m is None:
        raise ConfigError(f"{path}: not a PLY file (needs a 'ply' first line and an 'end_header' line in its "
                          "first 64 KiB)")
    fmt, elements = _parse_ply_header(path, head[:m.start()].decode("ascii", "replace").splitlines())
    counts = {name: count for name, count, _ in elements}
    nv, nf = counts.get("vertex", 0), counts.get("face", 0)
    for what, n in (("vertices", nv), ("faces", nf)):
        if n > MAX_MESH_ELEMENTS:
            raise ConfigError(f"{path}: declares {n} {what}, above the limit {MAX_MESH_ELEMENTS}")
    if fmt.startswith("binary"):
        need = 0
        for _, count, props in elements:
            row = 0
            for kind, dt, _ in props:
                # a list holds at least its count and 3 items (a triangle)
                row += np.dtype(dt).itemsize if kind == "scalar" else np.dtype(dt[0]).itemsize + 3 * np.dtype(
                    dt[1]).itemsize
            need += count * row
        if size - m.end() < need:
            raise ConfigError(f"{path}: truncated: its header declares {nv} vertices and {nf} faces, which need at "
                              f"least {need} bytes, the file has {size - m.end()} after the header")
    return nv, nf
