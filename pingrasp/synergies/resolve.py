"""Where a synergy matrix comes from: the one resolution order.

pingrasp does not ship Santello's synergy matrix (M. Santello, M. Flanders,
J. F. Soechting, "Postural hand synergies for tool use", J. Neurosci. 18(23),
1998): it is data of the SynGrasp MATLAB toolbox (``SGsantelloSynergies``); the
user points pingrasp at a copy of it (or at any other matrix) through a path
argument, the scenario file, or the environment variable ``PINGRASP_SYNERGIES``.
Failing those, a hand's spec may name its own default basis (``[synergies]
default = FILE``): pingrasp's hands ship the bases derived from their own grasps
(:mod:`pingrasp.study.derive`), whose rows are the hand's joints.  See
:func:`find_synergies`.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

from ..exceptions import SynergyError
from .basis import SynergyBasis, fail
from .files import CSV_MEAN_COLUMN, MAT_QM_FILE, MAT_S_FILE, read_synergies

if TYPE_CHECKING:  # pragma: no cover
    from ..model.hand import Hand, HandSpec

ENV_VAR = "PINGRASP_SYNERGIES"

MISSING_MATRIX_HELP = f"""\
no synergy matrix given. pingrasp does not ship Santello's synergy matrix: it is data \
of the SynGrasp MATLAB toolbox (function SGsantelloSynergies, which loads the files \
{MAT_S_FILE} and {MAT_QM_FILE} of SynGrasp's utils folder), after M. Santello, \
M. Flanders and J. F. Soechting, "Postural hand synergies for tool use", \
J. Neurosci. 18(23), 1998.
Use SynGrasp's {MAT_S_FILE} and {MAT_QM_FILE} as they are (give their folder), or \
export them in MATLAB with SynGrasp on the path:
    [qm, S] = SGsantelloSynergies;   % S: 20 x 15 eigen-postures, qm: mean posture [rad]
    save('{MAT_S_FILE}', 'S'); save('{MAT_QM_FILE}', 'qm');
(or write a CSV with columns joint, {CSV_MEAN_COLUMN}, pc1, ..., pc15).
Then point pingrasp at the file or folder in one of three ways:
  1. pass its path explicitly (load_synergies(path), or the command-line option);
  2. give it as the synergies value in the scenario file;
  3. set the environment variable {ENV_VAR}=/path/to/it.
Or derive a basis from the hand's own grasps (pingrasp synergies derive --hand URDF \
--out FILE) and name it in the hand's spec: [synergies] default = "FILE".
"""


def hand_spec_of(hand: Hand | HandSpec | str | Path | None) -> HandSpec | None:
    """The spec of ``hand``: a Hand, a HandSpec, or a built-in name / URDF / spec path.

    A URDF path finds its spec beside it (``<stem>.toml``), as :class:`Hand` does;
    None when there is none.
    """
    from ..model.hand import Hand, HandSpec, resolve_hand_path

    if hand is None:
        return None
    if isinstance(hand, Hand):
        return hand.spec
    if isinstance(hand, HandSpec):
        return hand
    path = resolve_hand_path(hand)
    spec = path if path.suffix == ".toml" else path.with_suffix(".toml")
    return HandSpec.load(spec) if spec.is_file() else None


def default_synergy_path(hand: Hand | HandSpec | str | Path | None) -> Path | None:
    """The hand's default basis (its spec's ``[synergies] default``), or None if it names none.

    ``hand``: as :func:`hand_spec_of`.  A default the spec names but that does not
    exist is a SynergyError naming the spec.
    """
    spec = hand_spec_of(hand)
    if spec is None or spec.default_synergies is None:
        return None
    p = Path(spec.default_synergies)
    if not p.exists():
        raise fail(
            p,
            f"the hand's default synergy basis (the [synergies] default of {spec.path}) "
            "is not there: no such file",
        )
    return p


def find_synergies(
    path: str | Path | None = None,
    scenario_value: str | Path | None = None,
    *,
    hand: Hand | HandSpec | str | Path | None = None,
) -> Path | None:
    """The synergy file to use, or None when none is given (the caller runs the full model).

    Resolution order: the explicit ``path``; then ``scenario_value`` (the scenario
    file's value, which the caller resolves against the scenario's folder; an empty
    string counts as not given); then the environment variable ``PINGRASP_SYNERGIES``
    (empty counts as unset); then, when ``hand`` is given (a Hand, HandSpec, or a
    built-in name / URDF / spec path), the hand's default basis named by its spec
    (:func:`default_synergy_path`).  A given path that does not exist is a
    SynergyError naming it and where it came from.
    """
    if path is not None and str(path).strip() == "":
        raise SynergyError("synergy matrix path: an empty path was given")
    env = os.environ.get(ENV_VAR, "")
    for value, origin in (
        (path, "the path given"),
        (scenario_value, "the scenario's synergies value"),
        (env, f"environment variable {ENV_VAR}"),
    ):
        if value is None or str(value).strip() == "":
            continue
        p = Path(str(value).strip()).expanduser()
        if not p.exists():
            raise fail(p, f"synergy matrix not found (from {origin}): no such file or folder")
        return p
    return default_synergy_path(hand)


def load_synergies(
    path: str | Path | None = None,
    *,
    scenario_value: str | Path | None = None,
    joint_names: list[str] | None = None,
    hand: Hand | HandSpec | str | Path | None = None,
) -> SynergyBasis:
    """Load the synergy matrix: ``path``, else the scenario's value, else $PINGRASP_SYNERGIES,
    else the default basis of ``hand`` (named by its spec; see :func:`find_synergies`).

    When none is found this raises a SynergyError that explains where Santello's
    matrix comes from (SynGrasp's ``SGsantelloSynergies``), how to point pingrasp
    at it, and how to derive a hand's own basis; callers that fall back to the full
    joint model use :func:`find_synergies` instead.
    """
    found = find_synergies(path, scenario_value, hand=hand)
    if found is None:
        raise SynergyError(MISSING_MATRIX_HELP.rstrip())
    return read_synergies(found, joint_names=joint_names)
