"""Copy the headline figures of docs/validation.md into README.md, so that the README never
quotes a figure by hand.

    python benchmarks/readme_figures.py          # rewrite the README's block
    python benchmarks/readme_figures.py --check  # exit 1 if the README's block is stale

Both files hold the block between the lines `<!-- headline figures -->` and
`<!-- end headline figures -->`: a table `| figure | value |` in docs/validation.md, a list in
the README."""
import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
START, END = "<!-- headline figures -->", "<!-- end headline figures -->"


def block(text: str, where: str) -> tuple[int, int]:
    """The span of the lines between the markers (exclusive)."""
    start = text.find(START)
    end = text.find(END)
    if start < 0 or end < start:
        raise SystemExit(f"{where}: no '{START}' ... '{END}' block")
    return start + len(START) + 1, end


def headline_rows(validation: str) -> list[tuple[str, str]]:
    """(figure, value) of each row of the validation page's headline table."""
    lo, hi = block(validation, "docs/validation.md")
    rows = []
    for line in validation[lo:hi].splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) != 2 or cells[0] in ("figure", "") or set(cells[0]) <= {"-"}:
            continue
        rows.append((cells[0], cells[1]))
    if not rows:
        raise SystemExit("docs/validation.md: the headline table has no rows")
    return rows


def readme_with_figures(readme: str, rows) -> str:
    lo, hi = block(readme, "README.md")
    lines = "".join(f"- {figure}: {value}\n" for figure, value in rows)
    return readme[:lo] + lines + readme[hi:]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="only check; exit 1 if stale")
    args = parser.parse_args(argv)
    readme_path = ROOT / "README.md"
    readme = readme_path.read_text()
    rows = headline_rows((ROOT / "docs" / "validation.md").read_text())
    wanted = readme_with_figures(readme, rows)
    if args.check:
        if wanted != readme:
            print("README.md: the headline figures differ from docs/validation.md; run "
                  "python benchmarks/readme_figures.py", file=sys.stderr)
            return 1
        return 0
    readme_path.write_text(wanted)
    print(f"README.md: {len(rows)} headline figures from docs/validation.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
