"""Draw docs/img/architecture.png: the layers of docs/architecture.md, bottom-up, with their
modules (the same table that tests/unit/test_layers.py enforces).

    python benchmarks/architecture_figure.py
"""
import re
import textwrap
from pathlib import Path

from sphdem.app.plotting import plt, save_figure

ROOT = Path(__file__).resolve().parent.parent
#: modules per line inside a layer's band
WRAP = 110


def layers() -> list[tuple[str, str]]:
    text = (ROOT / "docs" / "architecture.md").read_text()
    block = text[text.index("<!-- layers -->"):text.index("<!-- end layers -->")]
    rows = []
    for line in block.splitlines():
        match = re.match(r"\|\s*(\d+ [^|]*)\|([^|]*)\|", line)
        if match:
            rows.append((match.group(1).strip(), match.group(2).strip()))
    return rows


def main() -> Path:
    rows = layers()
    fig, ax = plt.subplots(figsize=(11, 0.62 * len(rows) + 0.6))
    for k, (name, modules) in enumerate(rows):
        ax.add_patch(plt.Rectangle((0.0, k), 1.0, 0.9, color=plt.cm.Blues(0.15 + 0.06 * k)))
        ax.text(0.01, k + 0.45, name, va="center", ha="left", fontsize=9, weight="bold")
        ax.text(0.2, k + 0.45, textwrap.fill(modules, WRAP), va="center", ha="left",
                fontsize=7, family="monospace")
    ax.annotate("", xy=(0.995, 0.1), xytext=(0.995, len(rows) - 0.2),
                arrowprops={"arrowstyle": "->", "color": "0.3"})
    ax.text(0.985, len(rows) / 2, "imports point down", rotation=90, ha="right", va="center",
            fontsize=8, color="0.3")
    ax.set_xlim(0, 1)
    ax.set_ylim(0, len(rows))
    ax.axis("off")
    ax.set_title("sphdem's layers (docs/architecture.md); a module imports its own layer or below")
    return save_figure(fig, ROOT / "docs" / "img" / "architecture.png")


if __name__ == "__main__":
    print(main())
