# Copyright 2026 swingfree_ros developers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""`swingfree compare BAG...`: per-move metrics of recorded bags, as a table, JSON or CSV,
with plots in the layout of the paper's Figs 13-16 (see swingfree_ros.bags.compare).

Many bags (or directories of bags) make one table; ``--jobs`` and ``--scheduler`` share
them among worker processes or a Dask cluster (swingfree_ros.bags.fleet).  A bag that
cannot be compared is one error line (exit 2) after the table of the others."""
import csv
import json
from pathlib import Path

from swingfree_ros.bags.common import BagError
from swingfree_ros.bags.compare import compare_fleet, format_table, plot_rows, public
from swingfree_ros.bags.fleet import JOBS
from swingfree_ros.frontends.cli.common import reading_bags


def register(subparsers):
    parser = subparsers.add_parser(
        'compare', help='compare the moves recorded in bags (table, JSON, CSV, plots)',
        description='For every move in the bags: method, parameters, duration, peak and '
                    'residual swing (potentiometer and ground truth), residual relative to '
                    'the unshaped move, tracking and final position error, peak spool '
                    'command and saturation time. Each bag is read once, chunk by chunk; '
                    'a directory of bags stands for the bags in it; one table for all.')
    parser.add_argument('bags', nargs='+', type=Path, metavar='BAG',
                        help='bag directories (or directories of bags)')
    parser.add_argument('--json', action='store_true', help='print the rows as JSON')
    parser.add_argument('--csv', type=Path, metavar='FILE', help='also write the rows as CSV')
    parser.add_argument('--plot', type=Path, metavar='DIR',
                        help='write per-move figures and a method overlay (PNG) to DIR')
    parser.add_argument('--jobs', type=JOBS.argument, default=JOBS.default, metavar='N',
                        help='compare the bags in N worker processes on this machine '
                             '(Dask local cluster when Dask is installed); default 1')
    parser.add_argument('--scheduler', metavar='ADDRESS',
                        help='compare the bags on the Dask cluster whose scheduler is at '
                             'ADDRESS (e.g. tcp://host:8786); its workers must see the bags '
                             'at the same paths')
    parser.add_argument('--progress', action='store_true',
                        help='show a progress bar while reading (default: on a terminal, '
                             'for large bags; not with --jobs or --scheduler)')
    parser.set_defaults(func=_run)


def _run(args):
    with reading_bags(args.bags):
        fleet = compare_fleet(args.bags, progress=True if args.progress else None,
                              keep_series=args.plot is not None, jobs=args.jobs,
                              scheduler=args.scheduler)
    rows = fleet.rows
    table = [public(r) for r in rows]
    if rows or not fleet.failures:
        if args.json:
            print(json.dumps(table, indent=2))
        else:
            print(format_table(rows))
    if args.csv:
        keys = list(dict.fromkeys(k for row in table for k in row))
        with open(args.csv, 'w', newline='') as handle:
            writer = csv.DictWriter(handle, fieldnames=keys)
            writer.writeheader()
            writer.writerows(table)
    if args.plot:
        written = plot_rows(rows, args.plot)
        if not args.json:
            print(f'{len(written)} plot(s) in {args.plot}')
    if fleet.failures:
        raise BagError(fleet.error())
    return 0
