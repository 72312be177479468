"""Benchmarks behind `swingfree bench`: one module per area, each with ``run(args)``.

A module may also define ``add_arguments(parser)`` for its own options and
``DESCRIPTION`` (one line).  Benchmarks print figures; they assert nothing.
"""
