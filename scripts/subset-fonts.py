#!/usr/bin/env python3
"""Writes the app's two font subsets to assets/fonts (needs fontTools: pip install fonttools).

egui draws text with Ubuntu-Light (proportional) or Hack (monospace), then egui's icons, then
the fallback. Ubuntu-Light and the icons are egui's own, unchanged. The subsets keep each
glyph's outline, hinting and kerning as they are, so what they cover is drawn exactly as by
the whole fonts; they only leave out what this app never draws from them:

- Hack-subset.ttf, the monospace font: Latin, Greek, punctuation, super/subscripts, arrows and the
  operators of numbers. Other characters of monospace text fall back to Ubuntu-Light.
- DejaVuSans-subset.ttf, the math fallback: what Ubuntu-Light lacks among the combining
  accents (x̂, θ̇), modifier letters (Kᵀ), super/subscripts and arrows, and every other
  character of the app's sources that Ubuntu-Light lacks (∈, ∓, ▶, …). Other math operators
  and shapes in a scenario's name are drawn as boxes.

Sources: Hack and Ubuntu-Light from the epaint_default_fonts crate in Cargo's registry,
DejaVu Sans from Debian's fonts-dejavu-core. Usage: scripts/subset-fonts.py
"""
import glob
import pathlib
import sys

from fontTools import subset
from fontTools.ttLib import TTFont

ROOT = pathlib.Path(__file__).resolve().parent.parent
OUT = ROOT / "assets" / "fonts"


def one(pattern):
    found = sorted(glob.glob(str(pathlib.Path.home() / ".cargo/registry/src/*" / pattern)))
    if not found:
        sys.exit(f"not found: {pattern} (run a cargo build first)")
    return found[-1]


EGUI_FONTS = pathlib.Path(one("epaint_default_fonts-0.37.*")) / "fonts"
DEJAVU = pathlib.Path("/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf")


def blocks(*ranges):
    return {c for first, last in ranges for c in range(first, last + 1)}


HACK = blocks(
    (0x20, 0x7E), (0xA0, 0xFF),  # Basic Latin, Latin-1
    (0x0370, 0x03FF),  # Greek (the status line's δ, τ)
    (0x2010, 0x2027), (0x2030, 0x203A),  # dashes, quotes, bullets, primes
    (0x2070, 0x209F),  # super- and subscripts
    (0x2190, 0x21FF),  # arrows
    (0x2212, 0x2213), (0x221E, 0x221E), (0x2248, 0x2248), (0x2260, 0x2265),  # − ∓ ∞ ≈ ≠ ≤ ≥
)
MATH = blocks(
    (0x0300, 0x036F),  # combining accents
    (0x1D2C, 0x1D6A),  # modifier letters (super- and subscript letters)
    (0x2016, 0x2016), (0x2032, 0x2037),  # ‖ and primes
    (0x2070, 0x209F), (0x20D0, 0x20DC),  # super/subscripts, combining dots above
    (0x2190, 0x21FF),  # arrows
)


def app_characters():
    """Every character of the sources, comments left out."""
    chars = set()
    for path in (ROOT / "src").rglob("*.rs"):
        for line in path.read_text(encoding="utf-8").splitlines():
            if not line.lstrip().startswith("//"):
                chars.update(ord(c) for c in line)
    return chars


def cmap(path):
    return set(TTFont(path).getBestCmap())


def write(source, name, wanted):
    options = subset.Options()
    options.layout_features = ["*"]
    options.name_IDs = ["*"]
    options.notdef_outline = True
    options.glyph_names = False
    options.hinting = True
    font = TTFont(source)
    present = wanted & set(font.getBestCmap())
    subsetter = subset.Subsetter(options)
    subsetter.populate(unicodes=sorted(present))
    subsetter.subset(font)
    font.save(OUT / name)
    print(f"{name}: {len(present)} characters, {(OUT / name).stat().st_size} bytes")


ubuntu = cmap(EGUI_FONTS / "Ubuntu-Light.ttf") | cmap(EGUI_FONTS / "egui-icons.ttf")
write(EGUI_FONTS / "Hack-Regular.ttf", "Hack-subset.ttf", HACK)
write(DEJAVU, "DejaVuSans-subset.ttf", (MATH | app_characters()) - ubuntu)
