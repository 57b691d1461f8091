"""The test report itself: the kernels in its header, the missing extras in its last lines."""

from __future__ import annotations

from pathlib import Path

import pytest

pytest_plugins = ["pytester"]
CONFTEST = Path(__file__).with_name("conftest.py").read_text()


def test_skips_for_a_missing_extra_are_named(pytester: pytest.Pytester) -> None:
    """Tests skipped with an install hint end the run with one line naming each extra, its
    count and the command that installs them; a skip without a hint is not counted."""
    pytester.makeconftest(CONFTEST)
    pytester.makepyfile(test_skips='''
        import pytest

        @pytest.mark.skipif(True, reason='needs pip install ".[robots]"')
        def test_robot(): pass

        def test_ray():
            pytest.importorskip("no_such_module_here", reason='needs pip install ".[ray]"')

        @pytest.mark.skipif(True, reason='needs pip install ".[robots]"')
        def test_other_robot(): pass

        @pytest.mark.skipif(True, reason="root writes anywhere")
        def test_root(): pass
    ''')
    result = pytester.runpytest("-p", "no:cacheprovider")
    result.assert_outcomes(skipped=4)
    result.stdout.fnmatch_lines(['skipped for missing extras: ray (1), robots (2); run them with '
                                 'pip install ".[ray,robots]"'])


def test_header_names_the_kernels(pytester: pytest.Pytester) -> None:
    """The report's header names numpy's SIMD extensions and the BLAS kernels."""
    pytester.makeconftest(CONFTEST)
    pytester.makepyfile(test_one="def test_one(): pass")
    result = pytester.runpytest("-p", "no:cacheprovider")
    result.stdout.fnmatch_lines(["kernels: numpy * SIMD *; BLAS *"])
