#!/usr/bin/env python3
"""Checks the documentation of a binpick source tree (ctest: DocsLinksResolve, ReadmeQuickStartIsWhatCiAndDemoRun).

  check_docs.py links SOURCE_DIR [--pending docs/a.md,docs/b.md]
      Every relative link and image in README.md and docs/*.md points to a file that exists, and a '#anchor' to a
      heading of that file (GitHub's slugs). --pending names pages other branches are still writing: a link to one of
      them may dangle until it is merged (it is reported, not failed).
  check_docs.py quickstart SOURCE_DIR
      README's "Two commands" section holds exactly two shell blocks of one command each: the demo (tools/demo.sh)
      and the test command, which .ci/run runs verbatim; both scripts exist and parse (bash -n); every data/ file the
      section says the demo writes or reads is named in tools/demo.sh.
  check_docs.py --self-test
      Plants a broken link, a broken anchor, a missing image, a CI command that differs from README's and a demo
      output the demo does not write in a temporary tree and checks each one is reported.
"""
import os
import re
import subprocess
import sys
import tempfile

LINK = re.compile(r'!?\[(?:[^\]\[]|\[[^\]]*\])*\]\(([^)\s]+)(?:\s+"[^"]*")?\)')
FENCE = re.compile(r'^```')


def strip_code(text):
    """The text without fenced blocks and inline code spans (links in code are not links)."""
    out, in_fence = [], False
    for line in text.split('\n'):
        if FENCE.match(line.strip()):
            in_fence = not in_fence
            out.append('')
            continue
        out.append('' if in_fence else re.sub(r'`[^`]*`', '', line))
    return '\n'.join(out)


def slug(heading):
    """GitHub's anchor for a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r'`', '', heading.strip().lower())
    text = re.sub(r'[^\w\- ]', '', text)
    return text.replace(' ', '-')


def anchors(path):
    seen, result = {}, set()
    with open(path, encoding='utf-8') as f:
        for line in strip_code(f.read()).split('\n'):
            m = re.match(r'^#{1,6}\s+(.*)$', line)
            if not m:
                continue
            base = slug(m.group(1))
            n = seen.get(base, 0)
            seen[base] = n + 1
            result.add(base if n == 0 else '%s-%d' % (base, n))
    return result


def doc_files(root):
    files = [os.path.join(root, 'README.md')]
    docs = os.path.join(root, 'docs')
    if os.path.isdir(docs):
        files += sorted(os.path.join(docs, f) for f in os.listdir(docs) if f.endswith('.md'))
    return [f for f in files if os.path.isfile(f)]


def check_links(root, pending=()):
    """Returns (errors, notes): one 'file:line: ...' string per broken link."""
    errors, notes = [], []
    pending = {os.path.normpath(p) for p in pending}
    for path in doc_files(root):
        with open(path, encoding='utf-8') as f:
            lines = strip_code(f.read()).split('\n')
        rel_file = os.path.relpath(path, root)
        for number, line in enumerate(lines, 1):
            for target in LINK.findall(line):
                if re.match(r'^[a-z]+:', target):
                    continue  # http:, https:, mailto:
                where = '%s:%d' % (rel_file, number)
                file_part, _, anchor = target.partition('#')
                dest = os.path.normpath(os.path.join(os.path.dirname(path), file_part)) if file_part else path
                rel_dest = os.path.relpath(dest, root)
                if not os.path.exists(dest):
                    if rel_dest in pending:
                        notes.append('%s: %s is pending (another branch writes it)' % (where, rel_dest))
                    else:
                        errors.append('%s: link to %s: no such file' % (where, target))
                    continue
                if anchor and dest.endswith('.md') and anchor not in anchors(dest):
                    errors.append('%s: link to %s: %s has no heading with anchor #%s' % (where, target, rel_dest, anchor))
    return errors, notes


def quick_start_blocks(readme_text):
    section = re.search(r'^## Two commands.*?$(.*?)^## ', readme_text, re.M | re.S)
    if not section:
        return None
    return re.findall(r'^```sh\n(.*?)^```', section.group(1), re.M | re.S)


def check_demo_files(root, readme_text):
    """Every data/ file the quick start says the demo writes or reads is one tools/demo.sh names."""
    section = re.search(r'^## Two commands.*?$(.*?)^## ', readme_text, re.M | re.S).group(1)
    demo_path = os.path.join(root, 'tools', 'demo.sh')
    if not os.path.isfile(demo_path):
        return []
    with open(demo_path, encoding='utf-8') as f:
        demo = f.read()
    return ['README.md: the quick start names %s, which tools/demo.sh never mentions' % p
            for p in sorted(set(re.findall(r'data/[\w./-]*\w', section))) if p not in demo]


def check_quickstart(root):
    errors = []
    with open(os.path.join(root, 'README.md'), encoding='utf-8') as f:
        readme_text = f.read()
    blocks = quick_start_blocks(readme_text)
    if blocks is None:
        return ['README.md: no "## Two commands" section']
    commands = [[line for line in b.split('\n') if line.strip() and not line.startswith('#')] for b in blocks]
    if len(commands) != 2 or any(len(c) != 1 for c in commands):
        return ['README.md: "Two commands" must hold two sh blocks of one command each, found %r' % commands]
    demo, test = commands[0][0].strip(), commands[1][0].strip()
    if demo != 'bash tools/demo.sh':
        errors.append('README.md: the first command is %r, not the demo (bash tools/demo.sh)' % demo)
    with open(os.path.join(root, '.ci', 'run'), encoding='utf-8') as f:
        ci_lines = [line.strip() for line in f if line.strip() and not line.startswith('#')]
    if test not in ci_lines:
        errors.append('.ci/run does not run README\'s test command %r verbatim (its commands: %r)' % (test, ci_lines))
    errors += check_demo_files(root, readme_text)
    for command in (demo, test):
        for script in re.findall(r'bash (\S+\.sh)', command):
            path = os.path.join(root, script)
            if not os.path.isfile(path):
                errors.append('README.md: %s does not exist' % script)
            elif subprocess.run(['bash', '-n', path]).returncode != 0:
                errors.append('README.md: %s does not parse (bash -n)' % script)
    return errors


def write(root, rel, text):
    path = os.path.join(root, rel)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, 'w', encoding='utf-8') as f:
        f.write(text)


def self_test():
    with tempfile.TemporaryDirectory() as root:
        write(root, 'README.md', '# x\n\n## Two commands\n\n```sh\nbash tools/demo.sh\n```\n\n```sh\nbash tools/test.sh\n```\n\n'
              '## Docs\n\n[ok](docs/a.md#the-part) [gone](docs/missing.md) [bad anchor](docs/a.md#nowhere)\n'
              '![pic](docs/images/none.png) [later](docs/later.md) `[code](docs/nope.md)`\n')
        write(root, 'docs/a.md', '# A\n\n## The part\n\n[back](../README.md#docs)\n')
        write(root, 'tools/demo.sh', 'echo demo\n')
        write(root, 'tools/test.sh', 'echo test\n')
        write(root, '.ci/run', '#!/usr/bin/env bash\nbash tools/other.sh\n')
        errors, notes = check_links(root, ['docs/later.md'])
        expected = ['docs/missing.md: no such file', 'has no heading with anchor #nowhere', 'docs/images/none.png: no such file']
        missing = [e for e in expected if not any(e in x for x in errors)]
        ok = not missing and len(errors) == 3 and len(notes) == 1
        q = check_quickstart(root)
        ok = ok and len(q) == 1 and 'does not run README' in q[0]
        write(root, '.ci/run', '#!/usr/bin/env bash\nbash tools/test.sh\n')
        ok = ok and check_quickstart(root) == []
        write(root, 'tools/demo.sh', 'echo demo > data/out.png\n')
        readme = open(os.path.join(root, 'README.md')).read()
        write(root, 'README.md', readme.replace('```sh\nbash tools/test.sh', 'It writes data/out.png and data/gone.png.\n\n```sh\nbash tools/test.sh'))
        q2 = check_quickstart(root)
        ok = ok and len(q2) == 1 and 'data/gone.png' in q2[0]
        print('self-test:', 'ok' if ok else 'FAILED', errors, notes, q, q2)
        return 0 if ok else 1


def main(argv):
    if argv[1:] == ['--self-test']:
        return self_test()
    if len(argv) < 3 or argv[1] not in ('links', 'quickstart'):
        print(__doc__)
        return 2
    root = argv[2]
    if argv[1] == 'links':
        pending = argv[argv.index('--pending') + 1].split(',') if '--pending' in argv else []
        errors, notes = check_links(root, pending)
        for n in notes:
            print('note:', n)
    else:
        errors = check_quickstart(root)
    for e in errors:
        print('error:', e)
    print('%s: %d problems' % (argv[1], len(errors)))
    return 1 if errors else 0


if __name__ == '__main__':
    sys.exit(main(sys.argv))
