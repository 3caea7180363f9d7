"""The benchmarks' markdown reports: printed row by row as they are measured (a GPU call cut
short keeps what it printed), and appended to a file at the end."""
from __future__ import annotations

from mjx_infant.jobs import bench


def machine_line(config: str, overrides: list[str]) -> str:
    return f"Machine: {bench.machine()}. Config: {config}" + "".join(f" --set {o}" for o in overrides)


class Table:
    def __init__(self, *lines: str):
        self.lines = list(lines)
        print("\n".join(self.lines), flush=True)

    def row(self, line: str) -> None:
        self.lines.append(line)
        print(line, flush=True)

    def append_to(self, path: str | None) -> None:
        if path:
            with open(path, "a") as f:
                f.write("\n" + "\n".join(self.lines) + "\n")
