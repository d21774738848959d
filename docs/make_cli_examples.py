"""Re-run the command transcripts of docs/cli.md, and put them in.

    python docs/make_cli_examples.py

Each transcript below is a code block of docs/cli.md whose first line is
``$ <its first command>``; the commands run this repository's ``pingrasp``
(``python -m pingrasp`` with the repository first on PYTHONPATH, whatever
installation a ``pingrasp`` on the PATH belongs to) in order in one temporary folder
(the later ones read the results of the earlier ones), with Santello's matrix
from $PINGRASP_SYNERGIES or ../shared/data (unset for the commands marked so),
and the block is replaced by what they printed (stdout and stderr, as a
terminal shows them; ``echo $?`` prints the exit code of the command before
it).  Paths are written relative to the repository (``urdf/hand.urdf``,
``../shared/...``); a block with ``keep_from`` shows the output of its first
command from that line on (after a ``...``).  The folder holds the files the
transcripts use: ``short.toml`` (the tripod stopped after 2 iterations),
``myhand.urdf`` (a spec without a default basis), ``broken.urdf`` (a copy of the
hand with six mistakes), and, for the error transcripts, two broken results
(``bad``: its JSON a list; ``bad2``: its .npz not an archive).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

DOCS = Path(__file__).resolve().parent
REPO = DOCS.parent
CLI_MD = DOCS / "cli.md"
SANTELLO = REPO.parent / "shared" / "data" / "santello_synergies.csv"
NO_MATRIX = "# its spec names no default basis; PINGRASP_SYNERGIES unset"


def setup(folder: Path) -> None:
    """short.toml (the tripod with max_iter = 2) and myhand.urdf (a spec without a basis)."""
    text = (REPO / "scenarios" / "tripod.toml").read_text()
    (folder / "short.toml").write_text(text + "\n[solver]\nmax_iter = 2\n")
    shutil.copy(REPO / "urdf" / "hand.urdf", folder / "myhand.urdf")
    spec = (REPO / "urdf" / "hand.toml").read_text()
    start = spec.index("[synergies]")
    end = spec.find("\n[", start + 1)
    spec = spec[:start] + spec[end + 1 :]
    (folder / "myhand.toml").write_text(spec)
    broken(folder, spec)


def broken(folder: Path, spec: str) -> None:
    """broken.urdf/.toml: the hand (spec without a default basis) with six mistakes."""
    urdf = (REPO / "urdf" / "hand.urdf").read_text()
    joint = urdf.index('<joint name="index_dip"')
    limit = urdf.index("<limit", joint)
    upper = urdf.index('upper="', limit) + len('upper="')
    urdf = urdf[:upper] + "0.5" + urdf[urdf.index('"', upper) :]
    (folder / "broken.urdf").write_text(urdf)
    edits = [
        ('urdf = "hand.urdf"', 'urdf = "broken.urdf"'),
        ('little = "little_distal"\n',
         'little = "little_distal"\nknuckle = "index_mcp_link"\nghost = "no_such_link"\n'),
        ('index_pip = { synergy = "index_pip_flexion", sign = 1.0, offset = 0.0 }\n', ""),
        ('synergy = "ring_pip_flexion"', 'synergy = "ring_pip_flex"'),
        ("\nring_mcp_abd = -0.1\n", "\nring_mcp_abd = 3.0\n"),
    ]  # fmt: skip
    for old, new in edits:
        if old not in spec:
            raise SystemExit(f"make_cli_examples: urdf/hand.toml no longer has {old!r}")
        spec = spec.replace(old, new, 1)
    (folder / "broken.toml").write_text(spec)


def prepare_errors(folder: Path) -> None:
    """bad (its .json a JSON list) and bad2 (its .npz not an archive), next to a result's."""
    result = folder / "pingrasp-out" / "tripod_synergy_5_j1+j2"
    (folder / "bad.json").write_text("[1, 2]\n")
    shutil.copy(result.with_suffix(".npz"), folder / "bad.npz")
    shutil.copy(result.with_suffix(".json"), folder / "bad2.json")
    (folder / "bad2.npz").write_text("not an archive\n")


def relative_paths(text: str, folder: Path) -> str:
    """Absolute paths of the run as a reader would type them from the repository."""
    for path, prefix in ((folder, ""), (REPO, ""), (REPO.parent, "../")):
        for p in {str(path), str(path.resolve())}:
            text = text.replace(p + os.sep, prefix)
    return text


# each block: the commands of one code block, in order (the order they run in), and what
# to write into the folder before them
BLOCKS = [
    {"commands": [f"pingrasp solve tripod --hand myhand.urdf   {NO_MATRIX}"]},
    {"commands": ["pingrasp solve tripod --synergies 5 --html tripod.html", "echo $?"]},
    {"commands": ["pingrasp solve tripod --hold --simulate --html tripod_hold.html", "echo $?"]},
    {"commands": ["pingrasp solve prismatic --full --objective j1"]},
    {"commands": ["pingrasp solve short.toml --full", "echo $?"]},
    {"commands": ["pingrasp solve tripod --hold --synergies 5", "echo $?"]},
    {
        "commands": [
            "pingrasp solve tripod --hold --synergies 5 --residual 0.1 --simulate",
            "echo $?",
        ]
    },  # fmt: skip
    {"commands": ["pingrasp simulate pingrasp-out/tripod_synergy_5_j1+j2.json", "echo $?"]},
    {"commands": ["pingrasp sweep --grasps tripod --n-z 5 1 --objectives j1+j2 --out sweep"]},
    {"commands": ["pingrasp show pingrasp-out/tripod_synergy_5_j1+j2"]},
    {
        "commands": [
            "pingrasp analyse pingrasp-out/tripod_synergy_5_j1+j2",
            "pingrasp analyse pingrasp-out/prismatic_full_all_j1 --mu 1 --normals object",
        ]
    },
    {"commands": ["pingrasp check-hand hand"]},
    {"commands": ["pingrasp check-hand broken.urdf", "echo $?"], "keep_from": "problems ("},
    {
        "commands": [
            "pingrasp solve nothere.toml",
            "pingrasp solve tripod --synergies 0",
            "pingrasp solve tripod --synergies 16",
            "pingrasp solve tripod --objective j3",
            "pingrasp check-hand nohand.urdf",
            "pingrasp show bad",
            "pingrasp analyse bad2",
            "pingrasp solve tripod --out /dev/null/results",
        ],
        "prepare": prepare_errors,
    },
]


def command(folder: Path) -> str:
    """A ``pingrasp`` command in ``folder`` that runs this repository's code (with PYTHONPATH
    set to it), not whichever installation a ``pingrasp`` on the PATH belongs to."""
    script = folder / "pingrasp"
    script.write_text(f'#!/bin/sh\nexec "{sys.executable}" -m pingrasp "$@"\n')
    script.chmod(0o755)
    return str(folder)


def run_block(commands: list[str], folder: Path, env: dict, keep_from: str | None = None) -> str:
    out, last = [], 0
    for k, cmd in enumerate(commands):
        out.append(f"$ {cmd}")
        if cmd == "echo $?":
            out.append(str(last))
            continue
        run_env = dict(env)
        if NO_MATRIX in cmd:
            run_env.pop("PINGRASP_SYNERGIES", None)
        proc = subprocess.run(
            cmd, shell=True, cwd=folder, env=run_env, capture_output=True, text=True, timeout=600
        )
        last = proc.returncode
        text = relative_paths((proc.stdout + proc.stderr).rstrip("\n"), folder)
        if keep_from is not None and k == 0:
            text = "...\n" + text[text.index(keep_from) :]
        if text:
            out.append(text)
    return "\n".join(out)


def replace_block(md: str, first: str, body: str) -> str:
    start = md.index(f"```\n$ {first}\n")
    end = md.index("```", start + 4)
    return md[:start] + "```\n" + body + "\n" + md[end:]


def main() -> int:
    env = dict(os.environ)
    if "PINGRASP_SYNERGIES" not in env and SANTELLO.is_file():
        env["PINGRASP_SYNERGIES"] = str(SANTELLO)
    md = CLI_MD.read_text()
    with tempfile.TemporaryDirectory() as d, tempfile.TemporaryDirectory() as b:
        folder = Path(d)
        env["PATH"] = os.pathsep.join([command(Path(b)), env.get("PATH", "")])
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(REPO), env.get("PYTHONPATH")]))
        setup(folder)
        for block in BLOCKS:
            commands = block["commands"]
            if "prepare" in block:
                block["prepare"](folder)
            body = run_block(commands, folder, env, block.get("keep_from"))
            md = replace_block(md, commands[0], body)
            print(f"ran: {commands[0]}")
    CLI_MD.write_text(md)
    print(f"wrote {CLI_MD}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
