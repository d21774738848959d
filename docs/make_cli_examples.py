"""Re-run the command transcripts of docs/cli.md that show solver output, and put them in.

    python docs/make_cli_examples.py

Each transcript below is a code block of docs/cli.md whose first line is
``$ <its first command>``; the commands run in order in one temporary folder
(the later ones read the results of the earlier ones), with Santello's matrix
from $PINGRASP_SYNERGIES or ../shared/data (unset for the commands marked so),
and the block is replaced by what they printed (stdout and stderr, as a
terminal shows them; ``echo $?`` prints the exit code of the command before
it). Transcripts that show no solve (argument errors, check-hand) are written
by hand.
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

# each block: the commands of one code block, in order
BLOCKS = [
    [f"pingrasp solve tripod --hand myhand.urdf   {NO_MATRIX}"],
    ["pingrasp solve tripod --synergies 5 --html tripod.html", "echo $?"],
    ["pingrasp solve prismatic --full --objective j1"],
    ["pingrasp solve short.toml --full", "echo $?"],
    ["pingrasp sweep --grasps tripod --n-z 5 1 --objectives j1+j2 --out sweep"],
    ["pingrasp show pingrasp-out/tripod_synergy_5_j1+j2"],
    [
        "pingrasp analyse pingrasp-out/tripod_synergy_5_j1+j2",
        "pingrasp analyse pingrasp-out/prismatic_full_all_j1 --mu 1 --normals object",
    ],
]


def setup(folder: Path) -> None:
    """short.toml (the tripod with max_iter = 2) and myhand.urdf (a spec without a basis)."""
    text = (REPO / "scenarios" / "tripod.toml").read_text()
    (folder / "short.toml").write_text(text + "\n[solver]\nmax_iter = 2\n")
    shutil.copy(REPO / "urdf" / "hand.urdf", folder / "myhand.urdf")
    spec = (REPO / "urdf" / "hand.toml").read_text()
    start = spec.index("[synergies]")
    end = spec.find("\n[", start + 1)
    (folder / "myhand.toml").write_text(spec[:start] + spec[end + 1 :])


def run_block(commands: list[str], folder: Path, env: dict) -> str:
    out, last = [], 0
    for cmd in commands:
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
        text = (proc.stdout + proc.stderr).rstrip("\n")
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
    env["PATH"] = os.pathsep.join([str(Path(sys.executable).parent), env.get("PATH", "")])
    md = CLI_MD.read_text()
    with tempfile.TemporaryDirectory() as d:
        folder = Path(d)
        setup(folder)
        for commands in BLOCKS:
            md = replace_block(md, commands[0], run_block(commands, folder, env))
            print(f"ran: {commands[0]}")
    CLI_MD.write_text(md)
    print(f"wrote {CLI_MD}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
