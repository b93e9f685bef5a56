"""Scene files: write the Mitsuba XML scene of the ship and the sea, and find a run's scene and hull mesh (no
Mitsuba import needed).

:func:`scene_files` resolves a run's (scene XML, hull mesh) pair, the one both ray-cast backends load.
``shipsim scene`` (or :func:`write_scene`) regenerates ``scenes/``: ``landing_craft.xml``, ``meshes/lcu1610.ply``
and ``meshes/sea.ply``. The XML loads in plain ``sionna.rt.load_scene`` too (ship placed 5 km down range on +x;
shipsim re-poses it on every pulse). The sea-water material is ITU-R P.527-6 sea water at the carrier (computed,
not hard-coded); shipsim's backend also installs a frequency-update callback so that a change of
``scene.frequency`` recomputes it.
"""

from __future__ import annotations

from pathlib import Path

from ..errors import ConfigError
from ..ship.hull import sea_plane
from ..ship.mesh import write_ply

XML = """<scene version="2.1.0">
    <!-- shipsim scene: the LCU 1610 landing craft as built (shipsim.ship.model, full load) and a flat sea. Frames: docs/conventions.md (earth z up,
         radar at the origin, line of sight along +x). Regenerate with `shipsim scene`. -->

    <!-- Sea water, ITU-R P.527-6 (double Debye with Meissner-Wentz salinity terms), {freq_ghz:g} GHz, {temp_c:g} degC, {sal:g} psu:
         eps = {eps_re:.3f} - j{eps_im:.3f}; Sionna takes eps' and the effective conductivity
         sigma_eff = eps'' omega eps0 = {sigma:.4f} S/m. -->
    <bsdf type="radio-material" id="sea_water">
        <float name="relative_permittivity" value="{eps_re:.6f}"/>
        <float name="conductivity" value="{sigma:.6f}"/>
        <float name="thickness" value="10.0"/>
    </bsdf>
    <bsdf type="itu-radio-material" id="hull_metal">
        <string name="type" value="metal"/>
        <float name="thickness" value="0.01"/>
    </bsdf>

    <shape type="ply" id="mesh-sea">
        <string name="filename" value="meshes/sea.ply"/>
        <boolean name="face_normals" value="true"/>
        <ref id="sea_water" name="bsdf"/>
    </shape>

    <shape type="ply" id="mesh-ship">
        <string name="filename" value="meshes/lcu1610.ply"/>
        <boolean name="face_normals" value="true"/>
        <transform name="to_world">
            <translate x="5000" y="0" z="0"/>
        </transform>
        <ref id="hull_metal" name="bsdf"/>
    </shape>
{walls}</scene>
"""

def scene_files(scene=None, hull_mesh=None):
    """(scene XML path, hull mesh path str): the given ones, or the packaged landing-craft scene and its hull. The
    hull mesh defaults to ``meshes/lcu1610.ply`` beside the scene. One-line errors name the missing file."""
    from ..resources import scene_path

    xml = Path(scene) if scene else scene_path()
    if not xml.is_file():
        raise ConfigError(f"scene: {xml}: scene file not found")
    hull = Path(hull_mesh) if hull_mesh else xml.parent / "meshes" / "lcu1610.ply"
    if not hull.is_file():
        raise ConfigError(f"ship.hull_mesh: {hull}: file not found")
    return xml, str(hull)


WALL = """
    <!-- {name}: a flat rectangle of ITU-R P.2040 {itu} ({thickness:g} m thick); its bounces are traced by Sionna -->
    <bsdf type="itu-radio-material" id="mat_{name}">
        <string name="type" value="{itu}"/>
        <float name="thickness" value="{thickness:g}"/>
    </bsdf>
    <shape type="ply" id="mesh-{name}">
        <string name="filename" value="meshes/{name}.ply"/>
        <boolean name="face_normals" value="true"/>
        <ref id="mat_{name}" name="bsdf"/>
    </shape>
"""


def write_scene(folder="scenes", frequency_hz=3.0e9, temperature_c=20.0, salinity_psu=35.0, overwrite=True,
                walls=(), xml_name="landing_craft.xml"):
    """Write the scene XML and its PLY meshes into ``folder``, each file atomically. Returns the XML path.
    ``frequency_hz`` [Hz], ``temperature_c`` [degC], ``salinity_psu`` [psu] set the sea-water values (checked
    before anything is written). ``walls``: further flat shapes, each a dict with ``name`` (the shape id is
    ``mesh-<name>``), ``corners`` (4 x 3 earth-frame corners [m], in order round the rectangle), optional
    ``material`` (an ITU-R P.2040 type of Sionna's ``itu-radio-material``: metal, concrete, brick, wood, glass,
    ...; default concrete) and ``thickness_m`` (default 0.3). ``xml_name``: the XML file name."""
    import math

    from ..io import atomic_write
    from ..sea.water import effective_conductivity, seawater_permittivity

    for name, v in (("frequency_hz", frequency_hz), ("temperature_c", temperature_c),
                    ("salinity_psu", salinity_psu)):
        if not math.isfinite(float(v)):
            raise ValueError(f"{name}: must be finite, got {v!r}")
    eps = complex(seawater_permittivity(frequency_hz, temperature_c, salinity_psu))
    sig = float(effective_conductivity(frequency_hz, temperature_c, salinity_psu))
    folder = Path(folder)
    (folder / "meshes").mkdir(parents=True, exist_ok=True)
    from ..ship.model import lcu1610

    v, f = lcu1610("full").mesh()  # the LCU 1610 as built (shipsim.ship.model), full load
    atomic_write(folder / "meshes" / "lcu1610.ply", lambda tmp: write_ply(tmp, v, f), overwrite)
    v2, f2 = sea_plane()
    atomic_write(folder / "meshes" / "sea.ply", lambda tmp: write_ply(tmp, v2, f2), overwrite)
    import numpy as np

    wall_xml = ""
    for w in walls:
        wn = str(w["name"])
        if not wn.replace("_", "").isalnum() or wn in ("ship", "sea"):
            raise ValueError(f"walls: name must be alphanumeric (not ship or sea), got {wn!r}")
        c = np.asarray(w["corners"], float)
        if c.shape != (4, 3) or not np.all(np.isfinite(c)):
            raise ValueError(f"walls[{wn}].corners: must be 4 x 3 finite values [m], got shape {c.shape}")
        atomic_write(folder / "meshes" / f"{wn}.ply",
                     lambda tmp, c=c: write_ply(tmp, c, np.array([[0, 1, 2], [0, 2, 3]])), overwrite)
        wall_xml += WALL.format(name=wn, itu=w.get("material", "concrete"), thickness=float(w.get("thickness_m", 0.3)))
    xml = XML.format(freq_ghz=frequency_hz / 1e9, temp_c=temperature_c, sal=salinity_psu, eps_re=eps.real,
                     eps_im=-eps.imag, sigma=sig, walls=wall_xml)
    p = folder / xml_name
    atomic_write(p, lambda tmp: Path(tmp).write_text(xml), overwrite)
    return p


#: largest scene XML file read [bytes]; deepest ``<include>`` nesting followed
MAX_SCENE_BYTES = 16 * 2**20
MAX_INCLUDE_DEPTH = 8
_XINCLUDE_NS = "http://www.w3.org/2001/XInclude"


def check_scene(xml, *, sea_reflect=False, hull_mesh=None):
    """Check a user's Mitsuba scene file before Mitsuba sees it (``shipsim validate``; the sionna backend's
    ``check``). The rule: every file the scene names (a shape's ``filename``, an ``<include>``, a bitmap, after
    ``$name`` substitution from ``<default>``) must lie under the scene file's own folder (symbolic links
    resolved), so no file outside the user's intent is read; an included file is checked the same way. Refused,
    one line naming the file and never quoting its contents: not UTF-8, not well-formed XML, a DOCTYPE or entity
    declaration (external entities, entity bombs), XInclude, a root other than ``<scene>``, a missing file, a mesh
    declaring more than :data:`shipsim.ship.mesh.MAX_MESH_ELEMENTS` vertices or faces or shorter than its header
    says, and, with ``sea_reflect``, a scene without the sea shape (id ``mesh-sea``). Returns the shape ids."""
    from ..ship.mesh import mesh_counts

    xml = Path(xml)
    ids = _check_scene_file(xml, xml.resolve().parent, bool(sea_reflect), 0)
    if hull_mesh is not None:
        mesh_counts(hull_mesh)
    return ids


def _check_scene_file(xml, root, sea_reflect, depth):
    import re
    import xml.etree.ElementTree as ET

    from ..errors import short_repr
    from ..ship.mesh import mesh_counts

    where = f"scene: {xml}"
    try:
        size = xml.stat().st_size
        if size > MAX_SCENE_BYTES:
            raise ConfigError(f"{where}: {size} bytes, above the limit {MAX_SCENE_BYTES} for a scene file")
        raw = xml.read_bytes()
    except OSError as e:
        raise ConfigError(f"{where}: cannot read the scene file ({e.strerror or type(e).__name__})") from None
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise ConfigError(f"{where}: not a text file in UTF-8 (byte {e.start})") from None
    if re.search(r"<!DOCTYPE|<!ENTITY", text, re.IGNORECASE):
        raise ConfigError(f"{where}: has a DOCTYPE or entity declaration, which a Mitsuba scene does not need "
                          "(external entities and entity expansion are refused)")
    try:
        tree = ET.fromstring(text)
    except ET.ParseError as e:
        line, col = e.position
        raise ConfigError(f"{where}: not well-formed XML (line {line}, column {col})") from None
    if tree.tag != "scene":
        raise ConfigError(f"{where}: the root element must be <scene>, got <{short_repr(tree.tag, 40)}>")
    defaults = {}
    for el in tree.iter():
        if isinstance(el.tag, str) and el.tag.startswith("{" + _XINCLUDE_NS + "}"):
            raise ConfigError(f"{where}: XInclude is not allowed in a scene (use files under the scene's folder)")
        if el.tag == "default" and "name" in el.attrib:
            defaults[el.attrib["name"]] = el.attrib.get("value", "")

    def subst(v):
        return re.sub(r"\$(\w+)", lambda m: defaults.get(m.group(1), m.group(0)), v)

    def inside(value, what):
        v = subst(value)
        if "$" in v:
            raise ConfigError(f"{where}: {what} {short_repr(value)} names an undefined parameter")
        p = Path(v)
        p = (xml.parent / p) if not p.is_absolute() else p
        rp = p.resolve()
        if rp != root and root not in rp.parents:
            raise ConfigError(f"{where}: {what} {short_repr(value)} is outside the scene's folder {root}: a scene "
                              "may only use files under its own folder")
        if not rp.is_file():
            raise ConfigError(f"{where}: {what} {short_repr(value)}: file not found")
        return rp

    ids = []
    for el in tree.iter():
        if el.tag == "include":
            if depth >= MAX_INCLUDE_DEPTH:
                raise ConfigError(f"{where}: <include> nested deeper than {MAX_INCLUDE_DEPTH}")
            inc = inside(el.attrib.get("filename", ""), "<include> file")
            ids += _check_scene_file(inc, root, False, depth + 1)
        for key, val in el.attrib.items():
            if key == "filename" and el.tag != "include":
                inside(val, f"<{el.tag}> filename")
        if el.tag == "string" and el.attrib.get("name") == "filename":
            f = inside(el.attrib.get("value", ""), "filename")
            if f.suffix.lower() in (".ply", ".obj"):
                mesh_counts(f)
        if el.tag == "shape" and "id" in el.attrib:
            ids.append(el.attrib["id"])
    if sea_reflect and depth == 0 and not any(i in ("mesh-sea", "sea") for i in ids):
        raise ConfigError(f"{where}: has no sea shape (id 'mesh-sea') but sea.reflect is true: add the sea, or set "
                          "sea.reflect: false")
    return ids
