"""``host bench``: run the virtual rig and write a measured dataset."""

from __future__ import annotations

import argparse
import textwrap

import numpy as np

HELP = "run the virtual bench (physics rig) and write a dataset + truth.json"

DESCRIPTION = """\
Run the source paper's whole experimental protocol on the virtual bench's
physics model and write a dataset in the contract format:

  OUT/rig.toml           nominal rig constants (what the rig's builder knows)
  OUT/static.csv         displacement at held pressures 0..300 kPa, 3 trials
  OUT/orifice_drop.csv   steady pressure drop of the 8 orifice meters
  OUT/sofd_drop.csv      steady pressure drop of the SOFD at 11 angles
  OUT/contraction.csv    tracked strokes at 250 kPa, 960 fps (orifices + SOFD)
  OUT/launch.csv         catapult launch heights at 0..100 % open, 8 trials
  OUT/truth.json         every hidden parameter (for tests only)
  OUT/README.md          says plainly what is measured and what is synthesized

Reads nothing. The same seed gives byte-identical files. The directory is
written atomically (an existing OUT is replaced whole).

Effects (off unless asked), as --effect NAME=MAGNITUDE:
{effects}
See docs/BENCH.md for the physics and each effect's signature.

--world random draws a foreign world instead of the preset: a rig of the
paper's kind whose structure differs from the bench's (viscoelastic latex,
gate print and servo lash, two or three gas nodes with wall heat exchange,
lever linkage, camera errors, the lab's own habits), written independently
of the bench and the models (docs/BENCH.md, "Foreign worlds"). The seed picks
the world. Its effects have the same names with their own physics, and their
magnitudes are in units that survive the change of form:
{world_effects}
A world's lab also drop-tests its exhaust path without the gate
(exhaust_drop.csv, docs/DATASET.md); --no-exhaust-drop leaves that test out,
as a lab that never measured its plumbing would.
"""


def _effects_text() -> str:
    from host.bench.effects import EFFECTS

    return "\n".join(
        f"  {e.name:20s} {e.unit} (realistic {e.realistic[0]:g}..{e.realistic[1]:g})"
        for e in EFFECTS.values()
    )


def _world_effects_text() -> str:
    from host.worlds.effects import EFFECTS

    pad = " " * 23
    return "\n".join(
        f"  {e.name:20s} {e.unit} (realistic {e.realistic[0]:g}..{e.realistic[1]:g})\n"
        + textwrap.fill(e.meaning, width=79, initial_indent=pad, subsequent_indent=pad)
        for e in EFFECTS.values()
    )


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.description = DESCRIPTION.format(
        effects=_effects_text(), world_effects=_world_effects_text()
    )
    parser.add_argument("out", metavar="OUT", help="output dataset directory")
    parser.add_argument("--preset", default=None, help="rig preset (default: paper)")
    parser.add_argument(
        "--world",
        choices=("random",),
        default=None,
        help="draw a foreign world (seeded by --seed) instead of a preset",
    )
    parser.add_argument(
        "--effect",
        action="append",
        default=[],
        metavar="NAME=MAGNITUDE",
        help="switch on a hidden effect (repeatable)",
    )
    parser.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    parser.add_argument(
        "--trials",
        type=int,
        default=None,
        help="trials per contraction and launch setting (default: protocol's 5 and 8)",
    )
    parser.add_argument(
        "--supply-kpa",
        default=None,
        metavar="P1,P2,...",
        help="run every contraction and launch setting at each of these supply pressures "
        "(e.g. 150,200,250,300; default: the regulated supply only)",
    )
    parser.add_argument(
        "--no-exhaust-drop",
        action="store_true",
        help="--world only: write no exhaust_drop.csv (the lab did not test its exhaust path)",
    )
    parser.add_argument("--quiet", action="store_true", help="no progress on stderr")


def run(args: argparse.Namespace) -> int:
    if args.world is not None:
        if args.preset is not None:
            from host.errors import InputError

            raise InputError("--world and --preset are alternatives; give one")
        from host.worlds import effects as world_effects
        from host.worlds import generate as generate_world

        ws = generate_world(
            args.out,
            seed=args.seed,
            effects=world_effects.parse(args.effect),
            trials=args.trials,
            progress=not args.quiet,
            exhaust_path=not args.no_exhaust_drop,
        )
        _print_heights(ws.tables["launch"])
        print(f"wrote {args.out}")
        return 0
    if args.no_exhaust_drop:
        from host.errors import InputError

        raise InputError("--no-exhaust-drop applies to --world random (the preset writes none)")
    from host.bench import effects, generate

    chosen = effects.parse(args.effect)
    levels = _levels(args.supply_kpa)
    session = generate(
        args.out,
        preset=args.preset or "paper",
        effects=chosen,
        seed=args.seed,
        trials=args.trials,
        progress=not args.quiet,
        supply_kpa=levels,
    )
    _print_heights(session.launch)
    print(f"wrote {args.out}")
    return 0


def _levels(text: str | None) -> list[float] | None:
    """``--supply-kpa 150,200,250``: the pressures, or None."""
    if text is None:
        return None
    from host.errors import InputError

    try:
        return [float(v) for v in text.split(",")]
    except ValueError:
        raise InputError(f"--supply-kpa {text!r}: expected comma-separated kPa") from None


def _print_heights(launch: dict) -> None:
    from host.dataset.supply import level_index, level_means

    supply = launch.get("supply_kpa", np.zeros(len(launch["height_mm"])))
    level = level_index(supply)
    means = level_means(supply)
    for lv, mean in enumerate(means):
        if len(means) > 1:
            print(f"supply {mean:.0f} kPa:")
        for angle in sorted(set(launch["angle_deg"].tolist())):
            k = (launch["angle_deg"] == angle) & (level == lv)
            _print_setting(angle, launch["height_mm"][k])


def _print_setting(angle: float, h: np.ndarray) -> None:
    if h.size:
        sd = float(h.std(ddof=1)) if h.size > 1 else 0.0
        print(
            f"angle {angle:6.1f} deg: launch height {h.mean():7.1f} mm (sd {sd:4.1f}, n={h.size})"
        )
