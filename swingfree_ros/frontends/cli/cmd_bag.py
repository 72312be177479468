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

"""`swingfree bag info BAG`, `swingfree bag repair DIR` and `swingfree bag add-crcs DIR`: what
is in a bag and whether it verifies, making an interrupted or damaged recording readable
again, and giving an older recording the CRCs new ones carry (see swingfree_ros.bags)."""
import json
from pathlib import Path

from swingfree_ros.bags.reader import open_bag
from swingfree_ros.bags.repair import add_crcs, repair
from swingfree_ros.bags.windows import check_stamps
from swingfree_ros.frontends.cli.common import reading_bags


def register(subparsers):
    parser = subparsers.add_parser(
        'bag', help='inspect or repair rosbag2 recordings',
        description='Inspect (info) or repair rosbag2 recordings made by recorder_node.')
    commands = parser.add_subparsers(dest='bag_command', metavar='ACTION')
    commands.required = True
    info = commands.add_parser(
        'info', help='topics, counts, duration, moves and integrity of a bag',
        description='Topics with types and message counts, duration, storage, the moves '
                    'found (from the shaper\'s move descriptions), and whether every stored '
                    'CRC matches '
                    '(verified) or the files carry none (unverified). A corrupted chunk is '
                    'an error (exit 2).')
    info.add_argument('bag', type=Path, help='bag directory (or a single .mcap/.db3 split)')
    info.add_argument('--json', action='store_true', help='print JSON instead of text')
    info.add_argument('--stamps', action='store_true',
                      help='also read the stamped streams and report stamps that repeat, go '
                           'back or jump (how many, where)')
    info.set_defaults(func=_info)
    fix = commands.add_parser(
        'repair', help='make an interrupted or damaged recording readable',
        description='Keep every intact split, salvage the complete chunks that verify from '
                    'a truncated or corrupted MCAP split (chunks whose CRC fails are '
                    'dropped), roll back a db3 hot journal, and rebuild metadata.yaml. '
                    'Prints what was kept, salvaged, dropped and lost.')
    fix.add_argument('dir', type=Path, help='bag directory')
    fix.add_argument('--json', action='store_true', help='print JSON instead of text')
    fix.set_defaults(func=_repair)
    seal = commands.add_parser(
        'add-crcs', help='give the MCAP files of an older recording CRCs',
        description='Rewrite every MCAP file of the bag that carries no CRCs with chunk, '
                    'data-section and summary CRCs; every message stays byte-identical. '
                    'The CRCs vouch for the bytes as they are now, so run it on a bag that '
                    'reads correctly. Files that are cut off or corrupted are refused '
                    '(repair them first).')
    seal.add_argument('dir', type=Path, help='bag directory')
    seal.set_defaults(func=_add_crcs)
    record = commands.add_parser(
        'record-test-data', help='re-record the small bags of test/data with the system',
        description='Start the whole graph on a private loopback domain, run the paper move '
                    'unshaped, with ramp + cycloid and with ZV + cycloid, and record it.')
    record.add_argument('--out', type=Path, default=Path('test/data'), metavar='DIR',
                        help='where the bags go (default: test/data)')
    record.set_defaults(func=_record)


def bag_summary(path, stamps=False):
    """JSON-ready description of a bag (also used by tests): counts from the files'
    summaries, moves from the move descriptions and plans, with ``stamps`` the clock
    check of the stamped streams."""
    with open_bag(path) as bag:
        moves = [{'move_id': m.move_id, 'method': m.info.get('method'),
                  'start_time': m.start_time, 'duration': m.info.get('duration'),
                  'start': m.info.get('start'), 'target': m.info.get('target'),
                  'has_plan': m.has_plan}
                 for m in bag.moves(plans=True)]
        summary = {'path': str(bag.path), 'storage': bag.storage, 'files': bag.files,
                   'size_bytes': _size(bag.path), 'start_time': bag.start_ns * 1e-9,
                   'duration_s': bag.duration_s, 'message_count': bag.message_count,
                   'topics': [{'name': name, 'type': bag.types[name], 'count': count}
                              for name, count in sorted(bag.counts.items())],
                   'moves': moves, 'integrity': bag.integrity.as_dict()}
        if stamps:
            summary['stamps'] = [clock.as_dict() for clock in check_stamps(bag)]
        return summary


def _size(path):
    path = Path(path)
    return path.stat().st_size if path.is_file() else sum(
        p.stat().st_size for p in path.rglob('*') if p.is_file())


def _info(args):
    with reading_bags([args.bag]):
        summary = bag_summary(args.bag, stamps=args.stamps)
    if args.json:
        print(json.dumps(summary, indent=2))
        return 0
    print(f'bag:       {summary["path"]}')
    print(f'storage:   {summary["storage"]}, {summary["files"]} file(s), '
          f'{summary["size_bytes"] / 1e6:.2f} MB')
    print(f'duration:  {summary["duration_s"]:.3f} s, {summary["message_count"]} messages')
    print(f'integrity: {summary["integrity"]["summary"]}')
    width = max(len(t['name']) for t in summary['topics'])
    print('topics:')
    for topic in summary['topics']:
        print(f'  {topic["name"].ljust(width)}  {topic["count"]:8d}  {topic["type"]}')
    print(f'moves:     {len(summary["moves"])}')
    for move in summary['moves']:
        rel = move['start_time'] - summary['start_time']
        print(f'  #{move["move_id"]}  {move["method"]:<14} at +{rel:8.3f} s  '
              f'{move["start"]:.4f} -> {move["target"]:.4f} m in {move["duration"]:.3f} s'
              + ('' if move['has_plan'] else '  (no plan message)'))
    for clock in summary.get('stamps', ()):
        counts = ', '.join(f'{n} {kind}' for kind, n in clock['counts'].items() if n)
        print(f'stamps:    {clock["topic"]}: {counts or "in order"}')
        for kind, events in clock['examples'].items():
            for event in events:
                print(f'  {kind:<9} at +{event["at_s"]:.3f} s in {event["file"]}: '
                      f'{event["before"]:.6f} -> {event["after"]:.6f}')
    return 0


def _record(args):
    from swingfree_ros.ros.live.record_test_data import record_test_data
    for name, live in record_test_data(args.out).items():
        print(f'{args.out / name}: ' + ', '.join(
            f'{m["method"]} residual {m["residual_swing_deg"]:.3f} deg' for m in live))
    return 0


def _repair(args):
    with reading_bags([args.dir]):
        report = repair(args.dir)
    if args.json:
        print(json.dumps(report.as_dict(), indent=2))
        return 0
    print(f'repaired {report.path} ({report.storage}): {report.message_count} messages, '
          f'{report.duration_s:.3f} s in {len(report.kept) + len(report.salvaged)} file(s)')
    for name in report.kept:
        print(f'  kept      {name}')
    for item in report.salvaged:
        unverified = '' if item.get('verified', True) else ', unverified (no CRCs to copy)'
        print(f'  salvaged  {item["file"]}: {item["messages"]} messages, '
              f'{item["bytes_discarded"]} bytes discarded{unverified} ({item["reason"]})')
    for item in report.salvaged + report.lost:
        for chunk in item.get('dropped_chunks', ()):
            print(f'  dropped   {item["file"]} chunk {chunk["chunk"]} at byte '
                  f'{chunk["offset"]}: {chunk["reason"]}')
    for item in report.lost:
        print(f'  lost      {item["file"]}: {item["reason"]}')
    for name, count in sorted(report.counts.items()):
        print(f'  {name}: {count}')
    return 0


def _add_crcs(args):
    with reading_bags([args.dir]):
        outcomes = add_crcs(args.dir)
    for name, outcome in outcomes:
        print(f'{name}: {outcome}')
    return 0
