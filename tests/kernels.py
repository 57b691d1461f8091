"""The numerical kernels this process runs: numpy's SIMD extensions and each BLAS library's.

``python tests/kernels.py`` prints them; with ``--without AVX2,FMA3`` and ``--blas Sandybridge``
it exits 1 unless numpy runs without those extensions and every BLAS library with that kernel
(CI's second-CPU pass checks that its switches took effect before it runs the tests again).
"""

from __future__ import annotations

import argparse
import sys


def simd() -> list[str]:
    """numpy's SIMD extensions of the AVX and FMA families that are in use."""
    from numpy._core._multiarray_umath import __cpu_features__

    return [name for name, on in __cpu_features__.items() if on and name.startswith(("AVX", "FMA"))]


def blas() -> list[tuple[str, str]]:
    """``(library, kernel)`` of every BLAS loaded once numpy and scipy.linalg are imported."""
    import numpy  # noqa: F401
    import scipy.linalg  # noqa: F401
    from threadpoolctl import threadpool_info

    return [(f"{i.get('internal_api')} {i.get('version')} ({i.get('filepath')})",
             str(i.get("architecture", "?"))) for i in threadpool_info() if i.get("user_api") == "blas"]


def describe() -> str:
    """One line: numpy's version and SIMD extensions, the BLAS kernels."""
    import numpy as np

    kernels = ", ".join(f"{lib.split(' (')[0]} {arch}" for lib, arch in blas()) or "none loaded"
    return f"kernels: numpy {np.__version__} SIMD {' '.join(simd()) or 'baseline only'}; BLAS {kernels}"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--without", default="", help="comma-separated numpy SIMD extensions "
                        "that must be off")
    parser.add_argument("--blas", help="the kernel every BLAS library must run")
    args = parser.parse_args(argv)
    print(describe())
    bad = [f"numpy runs {name}" for name in simd() if name in args.without.split(",")]
    if args.blas is not None:
        bad += [f"{lib} runs {arch}, not {args.blas}" for lib, arch in blas() if arch != args.blas]
    for line in bad:
        print(f"kernels: the switch did not take effect: {line}", file=sys.stderr)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
