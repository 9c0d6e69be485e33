"""The Python build of a 2D random cloud against the Rust build, in one sitting.

    python examples/bench_build.py [--n 100000] [--repeat 5] [--rounds 2] [--bin PATH]

Both sides build the same cloud (uniformly random points in the unit square, written once to
a file the Rust side reads): the library's volume and h estimates, the gradient and the
Laplacian at order 2 with the default options, and the matrices: on the Python side numpy
positions in, ``scipy.sparse.csr_matrix`` out (``msph.Cloud``, ``msph.build_operators``,
``Operators.matrices()``), imports excluded; on the Rust side ``Cloud::from_positions``,
``OperatorBuilder::build`` and ``Operators::into_matrices`` (examples/bench_build.rs, whose
binary is ``--bin``, default the release build under the cargo target directory). Each side
does one warm-up build, then ``--repeat`` timed ones; the rounds alternate Rust and Python so
that both see the same machine. Prints the medians and their ratio.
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

    once()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        once()
        times.append(time.perf_counter() - t0)
    return times


def rust_times(binary: str, d: str, repeat: int) -> list:
    out = subprocess.run([binary, d, str(repeat)], check=True, capture_output=True, text=True)
    return [float(line) for line in out.stdout.split()]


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
        rust, py = [], []
        for r in range(args.rounds):
            rt = rust_times(args.bin, d, args.repeat)
            pt = python_times(p, args.repeat)
            rust += rt
            py += pt
            print(
                f"round {r + 1}: Rust median {statistics.median(rt):.3f} s, "
                f"Python median {statistics.median(pt):.3f} s, "
                f"ratio {statistics.median(pt) / statistics.median(rt):.3f}"
            )
    mr, mp = statistics.median(rust), statistics.median(py)
    print(
        f"{args.n} points, gradient + Laplacian, order 2, {args.rounds} x {args.repeat} builds "
        f"a side: Rust median {mr:.3f} s, Python median {mp:.3f} s, ratio {mp / mr:.3f}"
    )


if __name__ == "__main__":
    main()
