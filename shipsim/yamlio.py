"""Reading YAML input safely: scenario files and scatterer files.

Refused with a one-line :class:`ConfigError` naming the file: files that cannot be read or are not UTF-8 (a UTF-8
byte-order mark is accepted), invalid YAML, Python tags (safe loading only), duplicate keys in a mapping (naming the
key and both lines), documents nested deeper than :data:`MAX_DEPTH`, and documents whose alias expansion has more
than :data:`MAX_NODES` nodes (a "billion laughs" file of 1 KB expands to 10^9 nodes).
"""

from __future__ import annotations

from pathlib import Path

from .errors import ConfigError, short_repr

#: most nodes of a document after alias expansion
MAX_NODES = 1_000_000
#: deepest nesting of mappings and lists
MAX_DEPTH = 64
#: largest file read [bytes]
MAX_BYTES = 16 * 2**20


def _check_graph(root, path):
    import yaml

    # expanded size by an iterative post-order walk over the node graph (aliases are shared node objects)
    size, depth_of = {}, {}
    stack = [(root, 1, False)]
    while stack:
        node, depth, done = stack.pop()
        key = id(node)
        if depth > MAX_DEPTH:
            raise ConfigError(f"{path}:{node.start_mark.line + 1}: nested deeper than {MAX_DEPTH} levels")
        if isinstance(node, yaml.ScalarNode):
            size[key] = 1
            continue
        kids = ([k for pair in node.value for k in pair] if isinstance(node, yaml.MappingNode) else list(node.value))
        if done:
            total = 1 + sum(size[id(k)] for k in kids)
            if total > MAX_NODES:
                raise ConfigError(f"{path}: alias expansion exceeds {MAX_NODES} nodes (a YAML alias bomb?); "
                                  "refused")
            size[key] = total
            continue
        if key in size:
            continue
        if depth_of.get(key, 0) >= depth and key in depth_of:
            continue
        depth_of[key] = depth
        stack.append((node, depth, True))
        for k in kids:
            if id(k) not in size:
                stack.append((k, depth + 1, False))
        if isinstance(node, yaml.MappingNode):
            seen = {}
            for k, _v in node.value:
                if isinstance(k, yaml.ScalarNode):
                    if k.value in seen:
                        raise ConfigError(f"{path}:{k.start_mark.line + 1}: duplicate key {short_repr(k.value)} "
                                          f"(first on line {seen[k.value]})")
                    seen[k.value] = k.start_mark.line + 1


def parse_yaml(text, path="<string>"):
    """Parse YAML text with the checks of this module. Returns the document (None when empty)."""
    import yaml

    try:
        loader = yaml.SafeLoader(text)
        try:
            node = loader.get_single_node()
            if node is None:
                return None
            _check_graph(node, path)
            return loader.construct_document(node)
        finally:
            loader.dispose()
    except ConfigError:
        raise
    except RecursionError:
        raise ConfigError(f"{path}: nested deeper than {MAX_DEPTH} levels") from None
    except yaml.YAMLError as e:
        msg = " ".join(str(e).split())
        raise ConfigError(f"{path}: not valid YAML: {msg[:300]}") from None


def read_text(path, what="file"):
    """Read a UTF-8 text file (BOM accepted) with one-line errors naming it."""
    path = Path(path)
    if not path.exists():
        raise ConfigError(f"{path}: {what} not found")
    if not path.is_file():
        raise ConfigError(f"{path}: {what} is not a regular file")
    try:
        size = path.stat().st_size
        if size > MAX_BYTES:
            raise ConfigError(f"{path}: {what} is {size} bytes, above the limit {MAX_BYTES}")
        raw = path.read_bytes()
    except OSError as e:
        raise ConfigError(f"{path}: cannot read {what}: {e.strerror}") from None
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise ConfigError(f"{path}: {what} is not UTF-8 text (byte {e.start})") from None


def read_yaml(path, what="file"):
    """Read and parse a YAML file (see the module docstring)."""
    return parse_yaml(read_text(path, what), str(path))
