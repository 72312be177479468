"""Entry point of the `swingfree` command.

Subcommands live in modules ``swingfree_ros.cli.cmd_*``; each exposes
``register(subparsers)`` and sets ``func`` on its parser.  Library errors
(``ValueError`` and its subclasses) become one line on stderr and exit 2,
never a traceback.
"""
import argparse
import importlib
import pkgutil
import sys

import swingfree_ros.cli as cli_package


class CliError(Exception):
    """A user-facing error: printed as one line, exit status 2."""


def build_parser():
    parser = argparse.ArgumentParser(
        prog='swingfree',
        description='Swing-free moves of suspended loads: plan, simulate, record, compare.')
    subparsers = parser.add_subparsers(dest='command', metavar='COMMAND')
    subparsers.required = True
    for info in sorted(pkgutil.iter_modules(cli_package.__path__), key=lambda i: i.name):
        if info.name.startswith('cmd_'):
            module = importlib.import_module(f'{cli_package.__name__}.{info.name}')
            module.register(subparsers)
    return parser


def main(argv=None):
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        status = args.func(args)
    except (CliError, ValueError, OSError) as error:
        print(f'swingfree {args.command}: error: {error}', file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    return 0 if status is None else int(status)


if __name__ == '__main__':
    sys.exit(main())
