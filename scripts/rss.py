"""Resident memory of a running process, sampled from /proc, and the summary the soak
scripts print: first, last and peak RSS, and over the second half of the run (after
warm-up) the range and least-squares slope, so a process that grows memory shows it."""

from __future__ import annotations


def rss_mb(pid: int) -> float:
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    raise RuntimeError(f"no VmRSS for process {pid}")


def summarize(samples: list[tuple[float, float]], what: str) -> list[str]:
    """Summary lines for ``(seconds, MB)`` samples; ``what`` says what the run did."""
    first, last = samples[0][1], samples[-1][1]
    peak = max(s[1] for s in samples)
    lines = [f"{what} in {samples[-1][0]:.0f} s: RSS first {first:.1f} MB, last {last:.1f} MB, peak {peak:.1f} MB"]
    half = [s for s in samples if s[0] >= samples[-1][0] / 2]
    if len(half) >= 3:
        t = [s[0] / 60 for s in half]
        m = [s[1] for s in half]
        tm, mm = sum(t) / len(t), sum(m) / len(m)
        slope = sum((a - tm) * (b - mm) for a, b in zip(t, m)) / sum((a - tm) ** 2 for a in t)
        lines.append(
            f"second half ({half[0][0]:.0f}-{half[-1][0]:.0f} s): RSS {min(m):.1f}-{max(m):.1f} MB, "
            f"mean {mm:.1f} MB, slope {slope:+.2f} MB/min"
        )
    return lines
