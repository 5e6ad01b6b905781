"""Benchmarks' tables written into a hand-written document between two marker lines."""
import os


def write_tables(path, tables, begin, end, title):
    """``tables`` between the lines ``begin`` and ``end`` of ``path``, the text around them kept
    (a new file: ``# title`` and the markers)."""
    text = open(path).read() if os.path.exists(path) else f"# {title}\n\n{begin}\n{end}\n"
    head, rest = text.split(begin, 1) if begin in text else (text + "\n", end)
    tail = rest.split(end, 1)[1] if end in rest else ""
    with open(path, "w") as fh:
        fh.write(f"{head}{begin}\n{tables}{end}{tail}")
