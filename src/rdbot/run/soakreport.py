"""The chaos soak's summary, without I/O: its figures and violations in, the lines it prints out."""

from __future__ import annotations

from typing import Any

from rdbot.run.soakcheck import Invariant, Violation


def format_summary(figures: dict[str, Any], violations: list[Violation]) -> str:
    """The summary's lines: the faults, the orders, each watch's figures, then the invariants."""
    f = figures
    orders, line, brain, again = (f[k] for k in ("orders", "line", "brain", "reconnects"))
    kinds = ", ".join(f"{kind} {count}" for kind, count in f["faults"].items())
    lines = [
        f"soak summary: {f['took_s'] / 60:.1f} min ({f['minutes']:g} min of faults, a kill -9 every "
        f"~{f['kill_every_s']:g} s), seed {f['seed']}, speed {f['speed']:g}x",
        f"faults injected: {sum(f['faults'].values())} ({kinds}); "
        f"{f['dashboards_dropped']} dashboard(s) dropped",
        f"orders: {orders['placed']} placed ({orders['refused']} refused), {orders['delivered']} delivered "
        f"({orders['codes_typed']} codes typed), {orders['cancelled']} cancelled, {orders['failed']} failed, "
        f"{orders['open']} still open; {f['audit_rows']} audit rows",
        f"line: {line['silences']} silence(s) over {line['limit_s']:g} s seen by the base; it stopped within "
        f"{line['latest_stop_s']:.2f} s of its last command at the latest (to the 50 ms of a packet)",
        f"brain: {brain['workers']} worker(s) served, {brain['sampled']} sampled; resident memory peak "
        f"{brain['rss_peak_mb']:.0f} MB (limit {brain['rss_limit_mb']:g} MB)",
        f"dashboards: {again['made']} of {again['tried']} reconnects greeted, the slowest after "
        f"{again['slowest_s']:.1f} s; attempts refused: "
        f"{', '.join(f'{n} {why}' for why, n in sorted(again.get('refused', {}).items())) or 'none'}",
        f"collisions: {f['collisions']}",
    ]
    if violations:
        ordered = sorted(violations, key=lambda v: v.at_s)
        lines.append(f"invariants: {len(violations)} violation(s); the first: {ordered[0].describe()}")
        lines += [f"  {v.describe()}" for v in ordered[:20]]
    else:
        lines.append(f"invariants: all held ({'; '.join(Invariant)})")
    return "\n".join(lines)
