"""``hexleap lab bench``: batch throughput on 1 and 2 local Dask workers, same trials.

Both Dask runs do everything a batch does per trial (the trial on a worker, the result shipped
back, the trial file written), timed from the first submission to the last saved trial, after
each worker has imported the package and compiled one scene (start-up is not throughput). If
the physics dominates, two workers approach twice the rate; the ratio is reported with the
CPU it ran on, because on a shared machine other processes take their share; a control runs
the same trials on a plain process pool (no Dask, no files), so contention and Dask overhead
can be told apart. Each rate is the best of ``repeat`` runs.
"""

from __future__ import annotations

import os
import platform
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path

from hexleap.config_tables import check_number
from hexleap.cluster import make_client
from hexleap.lab.batch import execute, manifest, run_on_client
from hexleap.lab.batch_config import check_trials, load_batch_config
from hexleap.lab.kinds import TRIAL_KINDS
from hexleap.lab.store import ResultStore


def _cpu() -> float:
    return time.process_time()


def _warm_up(spec) -> None:
    """Import the trial kind's code and compile its scene once in this worker."""

    kind = TRIAL_KINDS[spec.kind]
    if kind.build_model is not None:
        kind.build_model(spec)


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


@dataclass
class BenchResult:
    trials: int
    duration: float
    rates: dict[int, float]
    """Trials per second by worker count."""
    failed: int
    plain_rates: dict[int, float]
    """The same trials on a plain process pool (no Dask, no result files): what the machine
    gives two processes right now, to tell contention from Dask overhead."""
    repeat: int = 1
    worker_cpu_s: float = float("nan")
    """CPU seconds the workers spent per trial (the physics), from the 2-worker runs."""
    client_cpu_s: float = float("nan")
    """CPU seconds this process (client and scheduler: result handling, files) spent per
    trial, from the same runs."""

    @property
    def ratio(self) -> float:
        return self.rates[2] / self.rates[1]

    def report(self) -> str:
        load = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
        lines = [f"CPU: {cpu_model()}, {os.cpu_count()} logical cores "
                 f"(load average {load[0]:.2f} at the end)",
                 f"{self.trials} trials of {self.duration:g} s simulated each, same trials "
                 f"on both runs ({self.failed} failed)"]
        for k, rate in self.rates.items():
            lines.append(f"{k} worker{'s' if k > 1 else ' '}: {rate:.3f} trials/s")
        lines.append(f"2 workers / 1 worker: {self.ratio:.2f}x (target >= 1.8x)")
        p = self.plain_rates
        lines.append(f"control, a plain process pool without Dask: {p[1]:.3f} and {p[2]:.3f} "
                     f"trials/s, {p[2] / p[1]:.2f}x" + (
                         " (below 1.8x without Dask too: other processes share the CPU)"
                         if p[2] / p[1] < 1.8 else ""))
        lines.append(f"(each rate is the best of {self.repeat} runs, to filter out other "
                     "processes' load)")
        w, c = self.worker_cpu_s, self.client_cpu_s
        lines.append(f"CPU per trial: {w:.3f} s in the workers (the trial), {c:.3f} s in this "
                     f"process (scheduling, results, files): with two idle cores two workers "
                     f"could reach {2 * w / (w + c):.2f}x")
        return "\n".join(lines)


def bench(config_path: str | Path, trials: int = 6, duration: float | None = None,
          repeat: int = 2) -> BenchResult:
    check_trials(trials)
    check_trials(repeat, "--repeat")
    config = load_batch_config(config_path)
    if duration is not None:
        duration = check_number("--duration", duration, lo=0.0, lo_open=True, hi=3600.0,
                                unit="s")
        config = replace(config, duration=float(duration))
    specs = [config.spec(i) for i in range(trials)]
    rates: dict[int, float] = {}
    plain: dict[int, float] = {}
    failed = 0
    cpu: dict[str, list[float]] = {"worker": [], "client": []}
    for _, workers in [(r, w) for r in range(repeat) for w in (1, 2)]:
        client, cluster = make_client(workers, None)
        try:
            client.run(_warm_up, specs[0])
            with tempfile.TemporaryDirectory(prefix="hexleap-bench-") as tmp:
                store = ResultStore(tmp)
                store.open(manifest(config))
                rows: dict = {}
                w0, c0 = sum(client.run(_cpu).values()), time.process_time()
                t0 = time.perf_counter()
                run_on_client(client, specs, store, rows)
                rates[workers] = max(rates.get(workers, 0.0),
                                     trials / (time.perf_counter() - t0))
                if workers == 2:
                    cpu["worker"].append((sum(client.run(_cpu).values()) - w0) / trials)
                    cpu["client"].append((time.process_time() - c0) / trials)
                failed = sum(bool(r.get("failed")) for r in rows.values())
        finally:
            client.close()
            cluster.close()
        with ProcessPoolExecutor(workers) as pool:
            list(pool.map(_warm_up, [specs[0]] * workers))
            t0 = time.perf_counter()
            list(pool.map(execute, specs))
            plain[workers] = max(plain.get(workers, 0.0), trials / (time.perf_counter() - t0))
    return BenchResult(trials, config.duration, rates, failed, plain, repeat,
                       min(cpu["worker"]), min(cpu["client"]))
