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

"""The README and docs/*.md point at things that exist, and the commands they show parse.

What is checked, in README.md and every docs/*.md:

* every relative Markdown link ``[text](target)`` resolves to a file or directory of the
  repository, and a ``#anchor`` on a Markdown target names one of its headings (GitHub's
  heading ids: lower case, punctuation dropped, spaces to hyphens);
* every repository path written in the text (``docs/…``, ``config/…``, ``test/…``,
  ``swingfree_ros/…``, ``launch/…``) exists; a ``*`` in it is a glob that must match;
* every ``swingfree`` command shown, in a fenced block (a ``$ swingfree …`` line in any block,
  or a ``swingfree …`` / ``.venv/bin/swingfree …`` line in a ``sh`` block) or in an inline
  code span, names existing subcommands, and every ``--flag`` in it is an option of that
  subcommand (``swingfree <sub> --help`` lists it).

Convention for the commands: a command written as a synopsis — with ``[optional]`` parts,
``a|b`` alternatives or ``…`` — is only checked for its subcommands and flags.  Any other
command with arguments is parsed whole by the real parser
(``swingfree_ros.frontends.cli.main.build_parser``), without running it, after replacing its
placeholders: a placeholder is a word in capitals (``BAG``,
``DIR``, ``FILE``, ``YAML``, ``ID``, ``N``, ``HZ``, …) and stands for a value of the kind
named in ``PLACEHOLDERS``; a capitalised word not listed there fails the test, so a new
placeholder is added there on purpose.  A bare ``swingfree <sub>`` in the text names the
command and is checked for its subcommands only.
"""
import contextlib
import glob
import io
import re
import shlex
from pathlib import Path

import pytest

from swingfree_ros.frontends.cli.main import build_parser

ROOT = Path(__file__).resolve().parent.parent
DOCUMENTS = [ROOT / 'README.md'] + sorted((ROOT / 'docs').glob('*.md'))

#: Placeholder -> a value of its kind, for parsing a shown command whole.
PLACEHOLDERS = {
    'BAG': 'bag', 'DIR': 'out', 'FILE': 'out.csv', 'YAML': 'rig.yaml', 'ID': '1', 'N': '1',
    'HZ': '500', 'P': '1', 'G': '1', 'S': '1.0', 'M': 'zv', 'AREA': 'shaping',
}
REPOSITORY_PATH = re.compile(
    r'(?<![\w/.<>-])((?:docs|config|test|swingfree_ros|launch)/[\w./*-]*[\w*/])')
LINK = re.compile(r'\[[^\]]*\]\(([^)\s]+)\)')
FENCE = re.compile(r'^```(\w*)\n(.*?)^```', re.MULTILINE | re.DOTALL)
INLINE_CODE = re.compile(r'`((?:[^`\n]|\n(?!\n))+)`')   # may wrap, not across a blank line
SYNOPSIS = re.compile(r'[\[\]|…]|\.\.\.')


def _text(path):
    return path.read_text(encoding='utf-8')


def _relative(path):
    return path.relative_to(ROOT).as_posix()


def heading_ids(path):
    """GitHub's ids of the Markdown headings of a file (code blocks skipped)."""
    text = FENCE.sub('', _text(path))
    ids = set()
    for line in text.splitlines():
        match = re.match(r'#{1,6}\s+(.*)', line)
        if match:
            title = match.group(1).strip().lower().replace('`', '')
            ids.add(re.sub(r'[^\w\- ]', '', title).replace(' ', '-'))
    return ids


def links(path):
    """(document, target) for every relative link, code blocks and code spans left out."""
    text = INLINE_CODE.sub('', FENCE.sub('', _text(path)))
    return [(path, target) for target in LINK.findall(text)
            if not re.match(r'[a-z]+:', target)]


def repository_paths(path):
    return [(path, found) for found in REPOSITORY_PATH.findall(_text(path))]


def shown_commands(path):
    """(document, command text) for every `swingfree` command the document shows."""
    text = _text(path)
    commands = []
    for language, body in FENCE.findall(text):
        for line in body.replace('\\\n', ' ').splitlines():
            line = line.strip()
            if line.startswith('$ '):
                line = line[2:]
            elif language not in ('sh', 'bash', 'shell'):
                continue
            line = re.sub(r'^\.venv/bin/', '', line)
            line = re.sub(r'\s+#.*$', '', line)
            if line.startswith('swingfree '):
                commands.append((path, line))
    for span in INLINE_CODE.findall(FENCE.sub('', text)):
        span = ' '.join(span.split())
        if span.startswith('swingfree '):
            commands.append((path, span.replace('\\|', '|')))
    return commands


def _subparsers(parser):
    for action in parser._actions:
        if action.__class__.__name__ == '_SubParsersAction':
            return action.choices
    return {}


def resolve_command(words):
    """The parser of the subcommand ``words`` names, and the words after the subcommands.

    A word ``a|b`` in a subcommand position must name subcommands in every alternative."""
    parser = build_parser()
    rest = list(words[1:])
    while rest and _subparsers(parser):
        choices = _subparsers(parser)
        alternatives = rest[0].split('|')
        missing = [name for name in alternatives if name not in choices]
        assert not missing, f'no subcommand {missing} of {parser.prog}'
        parser = choices[alternatives[0]]
        rest.pop(0)
    return parser, rest


def flags(words):
    """The --options a command names (synopsis brackets, alternatives and =values dropped)."""
    found = []
    for word in words:
        for part in re.split(r'[\[\]|]', word):
            if part.startswith('--'):
                found.append(part.split('=')[0])
    return found


def substitute(word):
    if re.fullmatch(r'[A-Z][A-Z0-9_]*', word):
        assert word in PLACEHOLDERS, f'unknown placeholder {word}: add it to PLACEHOLDERS'
        return PLACEHOLDERS[word]
    return word


def check_command(command):
    """Raise AssertionError naming what in ``command`` the real parser does not accept."""
    words = shlex.split(command)
    parser, rest = resolve_command(words)
    unknown = [flag for flag in flags(rest) if flag not in parser._option_string_actions]
    assert not unknown, f'{parser.prog} has no option {unknown}'
    if SYNOPSIS.search(command) or not rest:
        return
    argv = [substitute(word) for word in words[1:]]
    stderr = io.StringIO()
    with contextlib.redirect_stderr(stderr):
        try:
            build_parser().parse_args(argv)
        except SystemExit:
            raise AssertionError(stderr.getvalue().strip().splitlines()[-1]) from None


def _cases(collect):
    return [pytest.param(path, item, id=f'{_relative(path)}:{item}')
            for document in DOCUMENTS for path, item in collect(document)]


def test_every_document_is_found():
    names = {_relative(path) for path in DOCUMENTS}
    assert {'README.md', 'docs/design.md', 'docs/ros.md', 'docs/architecture.md'} <= names


def check_link(document, target):
    """Raise AssertionError if a relative link of ``document`` leads nowhere."""
    file_part, _, anchor = target.partition('#')
    destination = (document.parent / file_part).resolve() if file_part else document
    assert destination.exists(), f'{target}: no such file'
    if anchor and destination.suffix == '.md':
        assert anchor in heading_ids(destination), f'{target}: no such heading'


def check_path(named):
    assert glob.glob(str(ROOT / named)), f'{named}: no such path in the repository'


@pytest.mark.parametrize('document, target', _cases(links))
def test_relative_link_exists(document, target):
    check_link(document, target)


@pytest.mark.parametrize('document, named', _cases(repository_paths))
def test_named_repository_path_exists(document, named):
    check_path(named)


@pytest.mark.parametrize('document, command', _cases(shown_commands))
def test_shown_command_parses(document, command):
    check_command(command)


def test_readme_shows_commands():
    """The extraction finds the README's commands (so the parse test cannot pass empty)."""
    shown = [command for _, command in shown_commands(ROOT / 'README.md')]
    assert 'swingfree compare test/data/paper_moves' in shown
    assert any(command.startswith('swingfree bag info|repair') for command in shown)


@pytest.mark.parametrize('command, complaint', [
    ('swingfree plan --method zv --distnce 0.3', 'no option'),
    ('swingfree plan --method zv --distance far', 'invalid float value'),
    ('swingfree simulate --distance 0.3', 'required: --method'),
    ('swingfree bag info one two', 'unrecognized arguments'),
    ('swingfree plan --method M [--distnce D]', 'no option'),
    ('swingfree bag inf BAG', 'no subcommand'),
    ('swingfree simulate --model fast', 'invalid choice'),
    ('swingfree bringup --rate UNLISTED', 'unknown placeholder'),
])
def test_a_wrong_command_is_caught(command, complaint):
    with pytest.raises(AssertionError, match=complaint):
        check_command(command)


def test_a_wrong_link_heading_or_path_is_caught(tmp_path):
    page = tmp_path / 'page.md'
    page.write_text('# A `swingfree` title: (1)\n\n[a](missing.md) [b](page.md#no-such) '
                    '[c](page.md#a-swingfree-title-1) [d](https://example.org/x.md) '
                    '`[e](in-code.md)` and `swingfree_ros/ros/nodes/missing.py`\n')
    found = [target for _, target in links(page)]
    assert found == ['missing.md', 'page.md#no-such', 'page.md#a-swingfree-title-1']
    with pytest.raises(AssertionError, match='no such file'):
        check_link(page, 'missing.md')
    with pytest.raises(AssertionError, match='no such heading'):
        check_link(page, 'page.md#no-such')
    check_link(page, 'page.md#a-swingfree-title-1')
    [(_, named)] = repository_paths(page)
    with pytest.raises(AssertionError, match='no such path'):
        check_path(named)
