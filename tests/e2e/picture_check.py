"""The pictures, measured: text boxes from DejaVu Sans's own advance widths
(tools/font_widths.py reads the font files), overlaps, the canvas, the legend;
and a PNG decoded with zlib. Shared by the picture tests."""
import os
import struct
import sys
import xml.etree.ElementTree as ET
import zlib

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools"))
import font_widths  # noqa: E402
from harness import check  # noqa: E402

NS = "{http://www.w3.org/2000/svg}"

CHARS = "".join(chr(c) for c in range(32, 127)) + font_widths.EXTRA
REGULAR = font_widths.widths(font_widths.REGULAR, CHARS)
BOLD = font_widths.widths(font_widths.BOLD, CHARS)
ASCENT, DESCENT = 0.928, 0.236  # DejaVu Sans, of the em (hhea)


def text_box(e, inherited_size):
    size = float(e.get("font-size", inherited_size))
    widths = BOLD if e.get("font-weight") == "bold" else REGULAR
    text = "".join(e.itertext())
    width = sum(widths.get(ch, 1.1) for ch in text) * size
    x, y = float(e.get("x")), float(e.get("y"))
    if e.get("text-anchor") == "middle":
        x -= width / 2
    elif e.get("text-anchor") == "end":
        x -= width
    return (x, y - ASCENT * size, x + width, y + DESCENT * size), text


def picture_problems(svg_text):
    """Overlapping text boxes, anything past the canvas, marks missing from the legend."""
    root = ET.fromstring(svg_text)
    width, height = float(root.get("width")), float(root.get("height"))
    size = float(root.get("font-size"))
    boxes = [text_box(e, size) for e in root.iter(NS + "text") if "".join(e.itertext())]
    problems = []
    for (x0, y0, x1, y1), text in boxes:
        if x0 < 0 or y0 < 0 or x1 > width or y1 > height:
            problems.append(f"outside the {width}x{height} canvas: {text!r} at {(x0, y0, x1, y1)}")
    ordered = sorted(boxes)
    for i, ((ax0, ay0, ax1, ay1), a) in enumerate(ordered):
        for (bx0, by0, bx1, by1), b in ordered[i + 1:]:
            if bx0 >= ax1:
                break
            if by0 < ay1 and ay0 < by1:
                problems.append(f"overlap: {a!r} and {b!r}")
    for e in root.iter(NS + "rect"):
        if float(e.get("x")) + float(e.get("width")) > width or float(e.get("y")) + float(e.get("height")) > height:
            problems.append(f"a {e.get('class')} rect past the canvas")
    legend = " ".join("".join(e.itertext()) for g in root.iter(NS + "g") if g.get("class") == "legend"
                      for e in g.iter(NS + "text"))
    used = {c for e in root.iter() for c in e.get("class", "").split()}
    for mark, words in (("seed", "S: the seed"), ("region", "robustness region"), ("cf-boundary", "boundary state"),
                        ("cf-min", "minimal counterfactual,"), ("target", "nearest state of a target"),
                        ("invalid", "invalid state"), ("policy", "light fill: the action of")):
        if (mark in used) != (words in legend):
            problems.append(f"mark {mark} {'drawn' if mark in used else 'not drawn'}, legend {legend!r}")
    return problems


def png_pixels(data):
    """(width, height, distinct colours) of an 8-bit RGB or RGBA PNG, decoded with zlib."""
    check(data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG")
    pos, idat, header = 8, b"", None
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    w, h, depth, colour_type = header[:4]
    check(depth == 8 and colour_type in (2, 6), f"PNG depth {depth}, colour type {colour_type}")
    bpp = 3 if colour_type == 2 else 4
    raw, stride, prev, colours = zlib.decompress(idat), w * bpp, bytearray(w * bpp), set()
    for row in range(h):
        kind, line = raw[row * (stride + 1)], bytearray(raw[row * (stride + 1) + 1:(row + 1) * (stride + 1)])
        for i in range(stride):  # undo the row filter
            a = line[i - bpp] if i >= bpp else 0
            b, c = prev[i], prev[i - bpp] if i >= bpp else 0
            if kind == 1:
                line[i] = (line[i] + a) & 255
            elif kind == 2:
                line[i] = (line[i] + b) & 255
            elif kind == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif kind == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        for i in range(0, stride, bpp * 7):
            colours.add(bytes(line[i:i + 3]))
        prev = line
    return w, h, colours


