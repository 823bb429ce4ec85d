"""One table from gi-render's flags to the `RenderSettings` fields, read by the command line,
the checkpoints and resume alike.

A setting has one name from the flag to the integrator: the field's (``-m`` is ``max_depth`` in
the parser, in `RenderSettings`, in a checkpoint's record and in the integrators' `Context`).
`SETTINGS` says, for each field, its option strings, whether a checkpoint records it (a resume
must not change it) and whether the integrators' `Context` takes it. Only the standard library
here, so that the commands answer ``--help`` before NumPy loads.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Setting:
    """One `RenderSettings` field and how the command line and the checkpoints see it."""

    field: str
    flags: tuple[str, ...]  # gi-render's option strings for it (short first); () for none
    recorded: bool  # a checkpoint records it: a resume cannot change it
    estimator: bool = False  # the integrators' Context takes it (`integrators.make_context`)

    @property
    def flag(self) -> str:
        """The flag users know the setting by (the short one), for messages."""
        return self.flags[0] if self.flags else self.field


#: Every setting with a flag or a record, in the order checkpoints record them.
SETTINGS: tuple[Setting, ...] = (
    Setting("resolution", ("-r", "--resolution"), True),
    Setting("max_depth", ("-m", "--max-depth"), True, True),
    Setting("light_samples", ("-l", "--light-samples"), True, True),
    Setting("accumulate", ("-o", "--accumulate"), True, True),
    Setting("hemisphere", ("-H", "--hemisphere"), True, True),
    Setting("mode", ("--mode",), True),  # also --physical
    Setting("rr", ("--rr",), True, True),
    Setting("mis", ("--mis",), True, True),
    Setting("forced_first_bounce", ("--roulette-first-bounce",), True, True),  # the flag turns it off
    Setting("seed", ("--seed",), True),
    Setting("sampler", ("--sampler",), True),
    Setting("integrator", ("--integrator",), True),
    Setting("lens_radius", ("-b", "--lens-radius"), True),
    Setting("focal_distance", ("-d", "--focal-distance"), True),
    Setting("region", ("-p", "--region"), True),
    Setting("adaptive", ("-a", "--adaptive"), True),
    Setting("aovs", ("--aov",), True),
    Setting("envmap", ("-e", "--envmap"), True),
    Setting("camera", ("--camera",), True),
    Setting("camera_settings", ("-c", "--camera-settings"), True),
    Setting("part", ("--part",), True),
    Setting("spp", ("-s", "--spp"), False),
    Setting("threads", ("-t", "--threads"), False),
    Setting("batch", ("--batch",), False),
    Setting("checkpoint", ("--checkpoint",), False),
    Setting("checkpoint_every", ("--checkpoint-every",), False),
)
BY_FIELD = {s.field: s for s in SETTINGS}

#: Files a checkpoint records by content too: (digest key, the setting naming the file).
DIGESTS = {"envmap_digest": "envmap", "camera_settings_digest": "camera_settings"}


def flags(field: str) -> tuple[str, ...]:
    """The option strings of a `RenderSettings` field (for `add_argument`)."""
    return BY_FIELD[field].flags


def flag_of(key: str) -> str:
    """The flag a recorded key is given with, for messages (``"max_depth"`` -> ``"-m"``)."""
    if key in DIGESTS:
        return f"{BY_FIELD[DIGESTS[key]].flag} (file content)"
    return BY_FIELD[key].flag if key in BY_FIELD else key


def recorded_keys() -> tuple[str, ...]:
    """The keys a checkpoint records: every recorded setting, each file's digest after it."""
    out = []
    for s in SETTINGS:
        if s.recorded:
            out.append(s.field)
            out += [k for k, f in DIGESTS.items() if f == s.field]
    return tuple(out)


def estimator_fields() -> tuple[str, ...]:
    """The settings the integrators' `Context` takes, by their one name."""
    return tuple(s.field for s in SETTINGS if s.estimator)
