"""The Python build of a 2D random cloud against the Rust build, in one sitting.

    python examples/bench_build.py [--n 100000] [--repeat 5] [--rounds 2] [--bin PATH]

Both sides build the same cloud (uniformly random points in the unit square, written once to
a file the Rust side reads): the library's volume and h estimates, the gradient and the
Laplacian at order 2 with the default options, and the matrices: on the Python side numpy
positions in, ``scipy.sparse.csr_matrix`` out (``msph.Cloud``, ``msph.build_operators``,
``Operators.matrices()``), imports excluded; on the Rust side ``Cloud::from_positions``,
``OperatorBuilder::build`` and ``Operators::into_matrices`` (examples/bench_build.rs, whose
binary is ``--bin``, default the release build under the cargo target directory). Each side
times ``--repeat`` builds a round, alternating one Rust build (a fresh process, after a
warm-up build of its own) and one Python build (in this process, warmed up by the builds
before it, and by one untimed build at the start), so that both see the same load on the
machine. Prints each round's medians of the wall time and of the CPU time (all threads; less
sensitive to other processes on a shared machine) and their ratios, then over all rounds.

Measured on a 2-core machine shared with other jobs (load average 11-13), 1e5 points, three
rounds of 5: medians of 15 builds a side, wall 3.287 s (Rust) and 3.293 s (Python), ratio
1.002; CPU 1.05 s and 1.10 s, ratio 1.047 (the rounds' ratios 0.93-1.11: the load). The
Python side's extra work is the int32 index arrays of the three matrices (~0.06 s to make,
and to free); the weights are not copied.
"""

import argparse
import os
import pathlib
import statistics
import subprocess
import tempfile
import time

import numpy as np

import msph

ROOT = pathlib.Path(__file__).resolve().parents[3]


def python_times(p: np.ndarray, repeat: int) -> list:
    def once() -> int:
        cloud = msph.Cloud(p)
        ops = msph.build_operators(cloud, ["gradient", "laplacian"])
        return sum(m.nnz for m in ops.matrices().values())

    times = []
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        once()
        times.append((time.perf_counter() - t0, time.process_time() - c0))
    return times


def rust_times(binary: str, d: str, repeat: int) -> list:
    out = subprocess.run([binary, d, str(repeat)], check=True, capture_output=True, text=True)
    return [tuple(float(v) for v in line.split()) for line in out.stdout.splitlines()]


def medians(t: list) -> tuple:
    return statistics.median(w for w, _ in t), statistics.median(c for _, c in t)


def line(what: str, rust: list, py: list) -> str:
    (rw, rc), (pw, pc) = medians(rust), medians(py)
    return (
        f"{what}: wall Rust {rw:.3f} s, Python {pw:.3f} s, ratio {pw / rw:.3f}; "
        f"CPU Rust {rc:.2f} s, Python {pc:.2f} s, ratio {pc / rc:.3f}"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=100_000)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--seed", type=int, default=7)
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    ap.add_argument("--bin", default=str(target / "release" / "examples" / "bench_build"))
    args = ap.parse_args()

    p = np.random.default_rng(args.seed).random((args.n, 2))
    with tempfile.TemporaryDirectory() as d:
        p.astype("<f8").tofile(os.path.join(d, "positions.bin"))
        python_times(p, 1)
        rust, py = [], []
        for r in range(args.rounds):
            rt, pt = [], []
            # Build by build, alternating, so that both sides see the same load.
            for _ in range(args.repeat):
                rt += rust_times(args.bin, d, 1)
                pt += python_times(p, 1)
            rust += rt
            py += pt
            print(line(f"round {r + 1}", rt, pt))
    print(line(f"{args.n} points, gradient + Laplacian, order 2, medians of {len(rust)}", rust, py))


if __name__ == "__main__":
    main()
