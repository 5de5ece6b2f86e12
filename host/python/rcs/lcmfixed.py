"""Decoders for LCM types of fixed size, one struct.unpack per message.

lcm-gen's Python decode reads each field group from a BytesIO and builds the
arrays of __init__ only to replace them: about 17 us a message, most of the
time of analysing a short run. A type whose fields are all primitive
numbers and fixed-size arrays (its .lcm file says so) has one layout, so
one precompiled struct.Struct decodes it. The result is an instance of the
generated class with the same attribute values (arrays as tuples, as
lcm-gen's decode gives them); any message that is not of that exact size
and fingerprint goes to the generated decode, which raises as before.

    fields = parse_lcm(Path("lcmtypes/arm_state_t.lcm").read_text())
    decode = fixed_decoder(arm_state_t, fields["arm_state_t"]) or arm_state_t.decode

Standard library only, like lcmlog.py.
"""
import re
import struct

# LCM primitive -> struct code (big-endian); boolean and byte are left to
# lcm-gen (it converts booleans), strings and nested types have no fixed size.
PRIMITIVES = {"int8_t": "b", "int16_t": "h", "int32_t": "i", "int64_t": "q", "float": "f", "double": "d"}
_FIELD = re.compile(r"^(\w+)\s+(\w+)\s*((?:\[\s*\w+\s*\])*)$")


def parse_lcm(text):
    """{struct name: [(type, field, dim or None), ...] or None} of one .lcm
    file's structs; None for a struct with a field this module cannot lay out
    (a type outside PRIMITIVES, a variable or multi-dimensional array)."""
    text = re.sub(r"/\*.*?\*/", " ", text, flags=re.S)
    text = re.sub(r"//[^\n]*", " ", text)
    out = {}
    for name, body in re.findall(r"\bstruct\s+(\w+)\s*\{(.*?)\}", text, flags=re.S):
        fields = []
        for stmt in (s.strip() for s in body.split(";")):
            if not stmt or stmt.startswith("const "):
                continue
            m = _FIELD.match(" ".join(stmt.split()))
            dims = re.findall(r"\[\s*(\w+)\s*\]", m.group(3)) if m else None
            if not m or m.group(1) not in PRIMITIVES or len(dims) > 1 or (dims and not dims[0].isdigit()):
                fields = None
                break
            fields.append((m.group(1), m.group(2), int(dims[0]) if dims else None))
        out[name] = fields
    return out


def fixed_decoder(cls, fields):
    """A decode(data) for the generated class cls laid out as `fields` (from
    parse_lcm), or None when they do not describe cls: other field names or
    order, or another encoded size. Messages of another size or fingerprint
    go to cls.decode."""
    if not fields or list(getattr(cls, "__slots__", ())) != [f[1] for f in fields]:
        return None
    layout = struct.Struct(">" + "".join(f"{n or ''}{PRIMITIVES[t]}" for t, _, n in fields))
    size = 8 + layout.size
    try:
        if len(cls().encode()) != size:
            return None
    except Exception:  # noqa: BLE001 (a class this module does not understand)
        return None
    lines, i = [], 0
    for _, name, n in fields:
        lines.append(f"    o.{name} = v[{i}:{i + n}]" if n else f"    o.{name} = v[{i}]")
        i += n or 1
    src = ("def decode(data):\n"
           "    if len(data) != SIZE or data[:8] != FP:\n"
           "        return SLOW(data)\n"
           "    v = UNPACK(data, 8)\n"
           "    o = NEW(CLS)\n" + "\n".join(lines) + "\n    return o\n")
    env = {"SIZE": size, "FP": cls._get_packed_fingerprint(), "SLOW": cls.decode,
           "UNPACK": layout.unpack_from, "NEW": object.__new__, "CLS": cls}
    exec(compile(src, f"<fixed decoder of {cls.__name__}>", "exec"), env)  # noqa: S102 (our own text)
    return env["decode"]
