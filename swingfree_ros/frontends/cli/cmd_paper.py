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

"""`swingfree paper`: reproduce the paper's simulation figures and key numbers."""
import json

from swingfree_ros.frontends.reports import paper


def _run(args):
    unknown = [n for n in args.only or [] if n not in paper.figure_names()]
    if unknown:
        raise ValueError(f'unknown figure(s) {", ".join(unknown)}; choose from '
                         f'{", ".join(paper.figure_names())}')
    written, rows = paper.write_report(args.out, only=args.only, table=not args.no_table)
    if args.json:
        print(json.dumps({'files': [str(p) for p in written],
                          'numbers': [dict(zip(('quantity', 'paper', 'swingfree_ros'), r))
                                      for r in rows]}, indent=2))
        return
    for path in written:
        print(f'wrote {path}')
    if rows:
        print()
        print(paper.markdown_table(rows), end='')


def register(subparsers):
    parser = subparsers.add_parser(
        'paper', help="reproduce the paper's figures 3-10 and key numbers",
        description="Write the paper's simulation figures (PNG) and a markdown table of its key "
                    'numbers beside this package\'s into --out.')
    parser.add_argument('--out', default='out/paper', metavar='DIR',
                        help='output directory, default out/paper')
    parser.add_argument('--only', action='append', metavar='FILE.png',
                        help='write only this figure (repeatable)')
    parser.add_argument('--no-table', action='store_true',
                        help='skip the key-numbers table (figures only)')
    parser.add_argument('--json', action='store_true', help='print JSON')
    parser.set_defaults(func=_run)
