"""From ball tracking to kicks: read a track, cut it into flights, fit every flight, tabulate the kicks.

Frames. A :class:`BallTrack` is in the project's axes: x along the pitch and z
across it, both from the centre spot (m), y up, y = 0 the centre of a ball
resting on the ground (m), t in seconds within a period. A plain CSV
(``t,x,y,z`` or ``t,x,z``) is read as already in these axes. Data read through
kloppy (an optional extra: ``pip install soccer-casadi[tracking]``) is first
transformed by kloppy to its ``secondspectrum`` coordinate system (metres,
origin at the centre spot, X along the pitch, Y across towards the top touch
line, Z the height), then x = X, z = -Y (keeping the axes right-handed with y
up) and y = Z - ``ground_level`` (the height the provider reports for a
resting ball; Hawk-Eye's is 0: its rolling balls read 0-3 cm).

Segmentation. Every contact — a kick, a bounce, a header — changes the ball's
velocity within a few milliseconds, while drag and gravity change it slowly.
At every boundary between two samples the velocity is estimated from the
:data:`WINDOW` samples before and the :data:`WINDOW` after (straight-line fits,
the height's fall under gravity removed first, on a 3-sample running median so
that a lone glitch does not look like a contact); a jump in the velocity of more
than :data:`JUMP_SPEED` that is the largest within a window is a contact when it
also breaks the ballistic path: one path (straight lines, gravity's fall removed)
through the 2 :data:`WINDOW` samples on each side fits :data:`BREAK_RATIO` times
worse than one on each side
(noise alone makes a few 3 m/s jumps per minute at 3 cm and 50 Hz). With heights,
a minimum near the ground that the ball falls into and rises out of by
:data:`MIN_HOP` is a touchdown too, however soft the bounce (:func:`touchdowns`). Gaps
in the data longer than :data:`MAX_GAP` end a stretch too. Between two contacts,
a stretch is a flight when it lasts :data:`MIN_FLIGHT_SAMPLES` samples and
(with heights) rises :data:`MIN_APEX` above the ground; otherwise it is a roll
or a dribble, counted but not fitted. A flight starts on the ground (a kick) or
in the air (a volley, a header, a bounce) and ends at a touchdown (height near
the ground) or a contact in the air.

Without heights (a ground-projected track) a roll cannot in general be told
from a low flight. Each fast stretch is taken for a flight from the ground to a
touchdown unless it decelerates significantly more than drag can slow any ball
flying that long at that speed (:func:`roll_test`: rolling resistance), and the
decision says which evidence it rests on: a roll by its deceleration, a flight
that ends in a bounce (the ball keeps its direction and loses speed: a
touchdown), or a flight by default, "a ground track cannot rule out a roll".
Every stretch's decision and its numbers are in :attr:`Segmentation.stretches`
and, for the fitted ones, in the kick table's ``decision`` column.

Every flight is fitted by :class:`~soccer_casadi.analysis.fitting.TrajectoryFit`
on one shared model (:func:`~soccer_casadi.analysis.fitting.fit_model`), so the
NLP is built once per length bucket, not once per kick.
"""

from __future__ import annotations

import csv
import gc
import json
import math
import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from soccer_casadi.analysis.fitting import DEFAULT_NOISE, DRAG_CD_RANGE, GROUND_START_HEIGHT, Observations, TrajectoryFit, fit_model
from soccer_casadi.errors import InputError, InputFileError
from soccer_casadi.model.params import Ground, ParameterError, Scenario

#: Samples on each side of a boundary for the velocity estimates.
WINDOW = 5
#: A velocity change (m/s) across a boundary above this is a contact.
JUMP_SPEED = 3.0
#: A contact's single ballistic path fits at least this many times worse than a path on each side.
BREAK_RATIO = 2.0
#: Smallest residual (m) the break test compares with (noise-free tracks).
NOISE_FLOOR = 0.005
#: A bounce in the heights falls and rises by at least this much (m) ...
MIN_HOP = 0.1
#: ... within this many samples on each side (0.24 s at 50 Hz).
HOP_SAMPLES = 12
#: A gap between samples (s) longer than this ends a stretch.
MAX_GAP = 0.25
#: Fewest samples of a flight that is fitted.
MIN_FLIGHT_SAMPLES = 10
#: Least apex (m above the ground) of a flight, with heights.
MIN_APEX = 0.5
#: Least mean speed (m/s) of a flight.
MIN_FLIGHT_SPEED = 4.0
#: A 2D stretch is a roll when it decelerates more than drag can slow a flying ball by this many standard errors.
ROLL_SIGMAS = 3.0
#: A bounce turns the horizontal velocity by less than this (degrees) ...
BOUNCE_TURN = 20.0
#: ... and speeds it up by less than this (m/s): ground friction only slows the ball.
BOUNCE_SPEEDUP = 0.5
#: A run of this many outliers at the start or end of a flight whose fit is not trusted is trimmed
#: and the flight fitted again (a trusted fit is kept as it is).
TRIM_RUN = 2
#: At most this many trim-and-refit passes per flight.
TRIM_PASSES = 3
#: Kloppy providers: the loader of their tracking data and its argument that the tracking file is
#: (kloppy 3.19: ``sportec.load`` and ``statsperform.load`` read events, not tracking).
KLOPPY_PROVIDERS = {
    "hawkeye": ("load", "ball_feeds"),
    "tracab": ("load", "raw_data"),
    "skillcorner": ("load", "raw_data"),
    "secondspectrum": ("load", "raw_data"),
    "sportec": ("load_tracking", "raw_data"),
    "signality": ("load", "raw_data_feeds"),
    "pff": ("load_tracking", "raw_data"),
    "statsperform": ("load_tracking", "ma25_data"),
    "metrica": ("load_tracking_epts", "raw_data"),
}
#: Columns of the kick table, in order (units in the README).
KICK_COLUMNS = (
    "kick", "event", "period", "t_kick", "x", "z", "start", "v0", "v0_se", "theta", "theta_se", "beta", "beta_se",
    "wx", "wx_se", "wy", "wy_se", "wz", "wz_se", "drag_scale", "drag_scale_se", "landing_t", "landing_x", "landing_z",
    "end", "samples", "dimension", "residual_rms_m", "outliers", "not_identifiable", "decision", "quality", "reasons",
    "fit_time_s",
)  # fmt: skip


@dataclass(frozen=True)
class BallTrack:
    """A ball track in the project's axes (see the module docstring).

    Attributes
    ----------
    t : numpy.ndarray
        Times (s) within the period, shape (n,), increasing within each period.
    position : numpy.ndarray
        Ball centre (m), shape (n, 3); the y column is NaN for a ground-projected track.
    period : numpy.ndarray
        Period (half) of each sample, shape (n,).
    source : str
        Where the track came from.
    """

    t: np.ndarray
    position: np.ndarray
    period: np.ndarray
    source: str

    @property
    def has_height(self) -> bool:
        """Whether the track has heights."""
        return not bool(np.all(np.isnan(self.position[:, 1])))


def read_csv(path: str | Path) -> BallTrack:
    """A track from a CSV with header ``t,x,y,z`` or ``t,x,z`` (s, m; project axes), optional ``period`` column."""
    observations = Observations.from_csv(path)
    with Path(path).open(newline="") as handle:
        header = [c.strip().lower() for c in next(csv.reader(handle))]
    period = np.ones(len(observations.t), dtype=int)
    if "period" in header:
        column = header.index("period")
        with Path(path).open(newline="") as handle:
            rows = list(csv.reader(handle))[1:]
        period = np.array([int(float(row[column])) for row in rows], dtype=int)
    return BallTrack(observations.t, observations.position, period, f"csv:{Path(path).name}")


def read_kloppy(path: str | Path, provider: str, ground_level: float = 0.0, **arguments: str) -> BallTrack:
    """A track read by kloppy's loader for ``provider``, converted to the project's axes.

    Parameters
    ----------
    path : str or Path
        The tracking file (Hawk-Eye: the ``.samples.ball`` file; its
        ``.samples.centroids`` sibling is used when ``player_centroid_feeds`` is not given).
    provider : str
        One of :data:`KLOPPY_PROVIDERS`.
    ground_level : float
        The height (m) the provider reports for the centre of a resting ball.
    **arguments : str
        Further arguments of the provider's loader (``meta_data=...``).
    """
    if provider not in KLOPPY_PROVIDERS:
        raise InputError(f"kloppy provider {provider!r} is not supported; use one of {', '.join(KLOPPY_PROVIDERS)}")
    try:
        import importlib

        module = importlib.import_module(f"kloppy.{provider}")
    except ImportError:
        raise InputError("reading tracking through kloppy needs the tracking extra: pip install 'soccer-casadi[tracking]'") from None
    path = Path(path)
    if not path.exists():
        raise InputFileError(f"tracking file {str(path)!r} does not exist")
    if provider == "hawkeye" and "player_centroid_feeds" not in arguments:
        if not path.name.endswith(".samples.ball"):
            raise InputFileError(f"{path.name}: a Hawk-Eye ball file ends in .samples.ball; or give --kloppy-arg player_centroid_feeds=FILE")
        sibling = path.with_name(path.name.replace(".samples.ball", ".samples.centroids"))
        if not sibling.exists():
            raise InputFileError(f"Hawk-Eye needs the player file too: give --kloppy-arg player_centroid_feeds=FILE (no {sibling.name})")
        arguments["player_centroid_feeds"] = str(sibling)
    loader, argument = KLOPPY_PROVIDERS[provider]
    load = getattr(module, loader)
    # kloppy 3.19 leaves its spooled temporary files to the garbage collector (a ResourceWarning
    # each): collected here, inside the filter, so the caller's warning filters do not see them.
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ResourceWarning)
        try:
            dataset = load(**{argument: str(path)}, **arguments)
            dataset = dataset.transform(to_coordinate_system="secondspectrum")
        except (ValueError, KeyError, TypeError, OSError) as error:
            raise InputFileError(f"kloppy could not read {path.name} as {provider}: {error}") from None
        finally:
            gc.collect()
    rows = []
    for frame in dataset.frames:
        ball = frame.ball_coordinates
        if ball is None or ball.x is None or not math.isfinite(ball.x):
            continue
        height = getattr(ball, "z", None)
        y = float(height) - ground_level if height is not None and math.isfinite(height) else math.nan
        rows.append((frame.period.id, frame.timestamp.total_seconds(), ball.x, y, -ball.y))
    if not rows:
        raise InputFileError(f"{path.name}: no ball positions")
    data = np.array(rows, dtype=float)
    order = np.lexsort((data[:, 1], data[:, 0]))
    data = data[order]
    keep = np.r_[True, (np.diff(data[:, 1]) > 0) | (np.diff(data[:, 0]) != 0)]
    data = data[keep]
    if np.isnan(data[:, 3]).any() and not np.isnan(data[:, 3]).all():
        data = data[~np.isnan(data[:, 3])]
    if np.all(data[:, 3] == -ground_level):
        # Every height exactly the resting one (Stats Perform's sample: z = 0 throughout): no heights measured.
        data[:, 3] = np.nan
    return BallTrack(data[:, 1], data[:, 2:5], data[:, 0].astype(int), f"kloppy-{provider}:{path.name}")


@dataclass(frozen=True)
class Flight:
    """One stretch of the track between two contacts that is fitted as a flight.

    Attributes
    ----------
    first, last : int
        Indices of its first and last samples in the track.
    kick_window, landing_window : tuple of float
        Where the contacts at its ends lie: between the neighbouring samples (s).
    start, end : str
        ``"ground"`` or ``"air"``; ``"touchdown"`` or ``"contact"``.
    event : str
        What starts it: ``"kick"`` (any player contact) or ``"bounce"`` (the
        previous flight touched down there and the ball kept its horizontal
        direction within :data:`BOUNCE_TURN` without speeding up).
    reason : str
        Why the segmenter took the stretch for a flight (:class:`Stretch`).
    """

    first: int
    last: int
    kick_window: tuple[float, float]
    landing_window: tuple[float, float]
    start: str
    end: str
    event: str
    reason: str = ""


@dataclass(frozen=True)
class Stretch:
    """What the segmenter decided about one stretch between two contacts, and why.

    Attributes
    ----------
    first, last : int
        Indices of its first and last samples in the track.
    kind : str
        ``"flight"`` (fitted), ``"roll"`` (rolling or dribbled: not fitted) or
        ``"short"`` (too few samples or too slow to say; not fitted).
    reason : str
        The evidence, with its numbers.
    """

    first: int
    last: int
    kind: str
    reason: str


@dataclass(frozen=True)
class Segmentation:
    """The contacts found in a track and the flights between them.

    Attributes
    ----------
    contacts : numpy.ndarray
        Index b of each contact (between samples b and b + 1).
    flights : list of Flight
    rolls : int
        Stretches between contacts that are not flights (rolls, dribbles, short pieces).
    stretches : list of Stretch
        Every stretch, flight or not, with the decision and its reason.
    """

    contacts: np.ndarray
    flights: list[Flight]
    rolls: int
    stretches: list[Stretch]


def _running_median(values: np.ndarray) -> np.ndarray:
    padded = np.r_[values[:1], values, values[-1:]]
    return np.median(np.stack([padded[:-2], padded[1:-1], padded[2:]]), axis=0)


def velocity_jumps(t: np.ndarray, position: np.ndarray, gravity: float = 9.80665) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Velocity before and after each boundary between samples b and b + 1, and the jump between them.

    Parameters
    ----------
    t : numpy.ndarray
        Times (s), shape (n,), without gaps.
    position : numpy.ndarray
        Positions (m), shape (n, 3); the y column may be NaN (not used then).
    gravity : float
        g (m/s^2): the height's fall -g t^2 / 2 is removed before the straight-line fits.

    Returns
    -------
    jumps : numpy.ndarray
        |v_after - v_before| (m/s), shape (n - 1,), NaN where the windows do not fit.
    before, after : numpy.ndarray
        Velocities (m/s), shape (n - 1, 3), from the WINDOW samples on each side (NaN
        where they do not fit; the vertical one without gravity's change, NaN in 2D).
    """
    n = len(t)
    columns = [0, 2] if np.isnan(position[:, 1]).all() else [0, 1, 2]
    smooth = np.column_stack([_running_median(position[:, k]) for k in range(3)])
    smooth[:, 1] += 0.5 * gravity * (t - t[0]) ** 2
    before, after = np.full((n - 1, 3), np.nan), np.full((n - 1, 3), np.nan)
    for b in range(WINDOW - 1, n - WINDOW):
        for part, out in ((slice(b - WINDOW + 1, b + 1), before), (slice(b + 1, b + 1 + WINDOW), after)):
            tau = t[part] - t[part].mean()
            for k in columns:
                out[b, k] = (tau @ (smooth[part, k] - smooth[part, k].mean())) / (tau @ tau)
    jumps = np.linalg.norm(np.nan_to_num(after - before)[:, columns], axis=1)
    jumps[np.isnan(before[:, 0]) | np.isnan(after[:, 0])] = np.nan
    return jumps, before, after


def touchdowns(height: np.ndarray) -> list[int]:
    """Bounces seen in the heights (m): indices m of minima below GROUND_START_HEIGHT out of which
    the ball rises and into which it fell by at least :data:`MIN_HOP` within HOP_SAMPLES samples (the
    contact then lies between samples m and m + 1). Catches the soft bounces whose velocity jump
    is below :data:`JUMP_SPEED`."""
    smooth = _running_median(height)
    found = []
    for m in range(1, len(smooth) - 1):
        if not (smooth[m] < GROUND_START_HEIGHT and smooth[m] <= smooth[m - 1] and smooth[m] < smooth[m + 1]):
            continue
        fell = smooth[max(0, m - HOP_SAMPLES) : m].max() - smooth[m]
        rises = smooth[m + 1 : m + 1 + HOP_SAMPLES].max() - smooth[m]
        if fell >= MIN_HOP and rises >= MIN_HOP:
            found.append(m)
    return found


def _breaks_ballistic(t: np.ndarray, position: np.ndarray, b: int, gravity: float = 9.80665) -> bool:
    """Whether one ballistic path (straight lines once the height's fall under gravity is removed)
    through 2 WINDOW samples on each side of boundary b fits more than BREAK_RATIO times worse than
    one on each side: a contact, not a burst of noise."""
    columns = [0, 2] if np.isnan(position[:, 1]).all() else [0, 1, 2]
    lifted = position.copy()
    lifted[:, 1] += 0.5 * gravity * (t - t[0]) ** 2
    left, right = slice(max(0, b - 2 * WINDOW + 1), b + 1), slice(b + 1, b + 1 + 2 * WINDOW)

    def rms(part: slice) -> float:
        tau = t[part] - t[part].mean()
        residuals = [lifted[part, k] - np.polyval(np.polyfit(tau, lifted[part, k], 1), tau) for k in columns]
        return float(np.sqrt(np.mean(np.square(residuals))))

    split = math.hypot(rms(left), rms(right)) / math.sqrt(2)
    return rms(slice(left.start, right.stop)) > BREAK_RATIO * max(split, NOISE_FLOOR)


def _bounce(before: np.ndarray, after: np.ndarray) -> bool:
    """Whether a contact that ends a flight keeps the horizontal direction and does not speed the ball up."""
    a, b = before[[0, 2]], after[[0, 2]]
    speed_in, speed_out = float(np.linalg.norm(a)), float(np.linalg.norm(b))
    if speed_in == 0.0 or speed_out == 0.0:
        return False
    turn = math.degrees(math.acos(max(-1.0, min(1.0, float(a @ b) / (speed_in * speed_out)))))
    return turn < BOUNCE_TURN and speed_out <= speed_in + BOUNCE_SPEEDUP


def segment(track: BallTrack, scenario: Scenario | None = None) -> Segmentation:
    """Find the contacts and the flights of a track (see the module docstring).

    ``scenario``: the ball and air that bound a flight's drag in the 2D roll test
    (:func:`roll_test`); default the project's.
    """
    scenario = scenario if scenario is not None else Scenario()
    t, position = track.t, track.position
    n = len(t)
    breaks = np.flatnonzero((np.diff(t) > MAX_GAP) | (np.diff(track.period) != 0) | (np.diff(t) <= 0))
    pieces = np.split(np.arange(n), breaks + 1)
    contacts, flights, rolls, stretches = [], [], 0, []
    for piece in pieces:
        if len(piece) < 2 * WINDOW + 1:
            rolls += 1
            stretches.append(Stretch(int(piece[0]), int(piece[-1]), "short", f"{len(piece)} samples between gaps"))
            continue
        jumps, before, after = velocity_jumps(t[piece], position[piece])
        filled = np.nan_to_num(jumps)
        found = [
            b for b in range(len(jumps))
            if filled[b] > JUMP_SPEED and filled[b] == filled[max(0, b - WINDOW) : b + WINDOW + 1].max()
        ]  # fmt: skip
        found = [b for b in found if _breaks_ballistic(t[piece], position[piece], b)]
        if track.has_height:
            found = sorted(found + [m for m in touchdowns(position[piece, 1]) if all(abs(m - b) > WINDOW for b in found)])
        contacts += [int(piece[b]) for b in found]
        bounds = [-1] + found + [len(piece) - 1]
        previous = None
        for a, b in zip(bounds[:-1], bounds[1:]):
            first, last = a + 1, b
            stretch = piece[first : last + 1]
            ends_in_bounce = b < len(piece) - 1 and _bounce(before[b], after[b])
            kind, reason = _decide(track, stretch, ends_in_bounce, scenario)
            stretches.append(Stretch(int(stretch[0]), int(stretch[-1]), kind, reason))
            if kind != "flight":
                rolls += 1
                previous = None
                continue
            bounced = previous is not None and previous.end == "touchdown" and _bounce(before[a], after[a])
            flight = _flight(track, piece, first, last, a >= 0, b < len(piece) - 1, "bounce" if bounced else "kick", reason)
            flights.append(flight)
            previous = flight
    return Segmentation(np.array(contacts, dtype=int), flights, rolls, stretches)


def _decide(track: BallTrack, stretch: np.ndarray, ends_in_bounce: bool, scenario: Scenario) -> tuple[str, str]:
    """(kind, reason) of a stretch between contacts (:class:`Stretch`)."""
    if len(stretch) < MIN_FLIGHT_SAMPLES:
        return "short", f"{len(stretch)} samples (< {MIN_FLIGHT_SAMPLES})"
    t, position = track.t[stretch], track.position[stretch]
    distance = np.linalg.norm(np.diff(position[:, [0, 2]], axis=0), axis=1).sum()
    speed = distance / (t[-1] - t[0])
    if speed < MIN_FLIGHT_SPEED:
        return "short", f"mean speed {speed:.1f} m/s (< {MIN_FLIGHT_SPEED:g}): a dribble or a ball at rest"
    if track.has_height:
        apex = float(np.max(position[:, 1]))
        if apex < MIN_APEX:
            return "roll", f"apex {apex:.2f} m (< {MIN_APEX:g} m)"
        return "flight", f"rises to {apex:.2f} m"
    test = roll_test(t, position, scenario)
    numbers = (
        f"decelerates at {test['deceleration']:.2f} +- {test['deceleration_se']:.2f} m/s^2; drag slows a ball flying "
        f"{t[-1] - t[0]:.2f} s at this speed by at most {test['flight_limit']:.2f} m/s^2 (C_d {DRAG_CD_RANGE[1]:g})"
    )
    if test["roll"]:
        return "roll", f"2D: {numbers}: rolling resistance"
    if ends_in_bounce:
        return "flight", f"2D: ends in a bounce (direction kept, speed lost); {numbers}"
    return "flight", f"2D, taken for a flight: {numbers}; a ground track cannot rule out a roll"


def roll_test(t: np.ndarray, position: np.ndarray, scenario: Scenario) -> dict:
    """Whether a ground-projected stretch decelerates more than drag can slow a flying ball: a roll.

    The stretch is taken as a flight from the ground at its first sample to the
    ground at its last (duration T): its vertical speed runs from g T / 2 to
    -g T / 2 and drag slows it horizontally by (rho C_d pi d^2 / (8 m)) |v| v_h
    on average, at most with C_d = :data:`DRAG_CD_RANGE`'s upper end 0.50 (the
    slowest published balls, below the drag crisis). A rolling ball also loses
    mu_r g to rolling resistance (about 1.1 m/s^2 on grass, 0.4-1.4 m/s^2 from the
    FIFA roll band of 4-10 m from 3.3 m/s; models/grounds/grass.toml). The
    observed mean deceleration is -2 c2 of a quadratic c0 + c1 t + c2 t^2 fitted
    to the positions along the stretch's principal direction; a roll when it
    exceeds the flight's limit by :data:`ROLL_SIGMAS` of its standard errors.

    Returns
    -------
    dict
        ``deceleration``, ``deceleration_se``, ``flight_limit`` (m/s^2), ``roll`` (bool).
    """
    horizontal = position[:, [0, 2]] - position[:, [0, 2]].mean(axis=0)
    direction = np.linalg.svd(horizontal, full_matrices=False)[2][0]
    along = horizontal @ direction
    tau = t - t.mean()
    design = np.c_[np.ones_like(tau), tau, tau**2]
    coefficients, *_ = np.linalg.lstsq(design, along, rcond=None)
    residual = along - design @ coefficients
    variance = float(residual @ residual) / max(len(t) - 3, 1)
    deceleration = -2.0 * coefficients[2] * np.sign(coefficients[1] or 1.0)
    deceleration_se = 2.0 * math.sqrt(variance * np.linalg.inv(design.T @ design)[2, 2])
    duration, speed = float(t[-1] - t[0]), abs(float(coefficients[1]))
    g = scenario.air.gravity
    vertical = g * (duration / 2.0 - np.linspace(0.0, duration, 101))
    mean_speed = float(np.mean(np.hypot(speed, vertical)))
    ball = scenario.ball
    k_over_m = scenario.air.density * DRAG_CD_RANGE[1] * math.pi * ball.diameter**2 / (8.0 * ball.mass)
    limit = k_over_m * speed * mean_speed
    return {
        "deceleration": float(deceleration),
        "deceleration_se": deceleration_se,
        "flight_limit": limit,
        "roll": bool(deceleration - ROLL_SIGMAS * deceleration_se > limit),
    }


def _flight(
    track: BallTrack, piece: np.ndarray, first: int, last: int, contact_before: bool, contact_after: bool, event: str,
    reason: str,
) -> Flight:
    t = track.t
    i, j = int(piece[first]), int(piece[last])
    step = float(np.median(np.diff(t[piece])))
    kick_window = (float(t[i - 1]), float(t[i])) if contact_before else (float(t[i]) - step, float(t[i]))
    landing_window = (float(t[j]), float(t[j + 1])) if contact_after else (float(t[j]), float(t[j]) + step)
    if track.has_height:
        start = "ground" if track.position[i, 1] < GROUND_START_HEIGHT else "air"
        end = "touchdown" if track.position[j, 1] < GROUND_START_HEIGHT else "contact"
    else:
        start, end = "ground", "touchdown"
    return Flight(i, j, kick_window, landing_window, start, end, event, reason)


def fit_flights(
    track: BallTrack,
    flights: Sequence[Flight],
    scenario: Scenario | None = None,
    noise: float = DEFAULT_NOISE,
) -> tuple[list[dict], list]:
    """Fit every flight; the kick table rows (:data:`KICK_COLUMNS`) and the fit results.

    Parameters
    ----------
    track : BallTrack
    flights : sequence of Flight
    scenario : Scenario or None
        Ball and air; default the project's ball and air, no ground (only the flight phase is used).
    noise : float
        Expected tracking noise (m).
    """
    scenario = scenario if scenario is not None else Scenario(ground=Ground(name="none"))
    shared = fit_model(scenario, ("drag",))
    rows, results = [], []
    for number, flight in enumerate(flights, start=1):
        began = time.perf_counter()
        result, original = _fit(track, flight, scenario, noise, shared), flight
        for _ in range(TRIM_PASSES):
            trimmed = None if result.quality["ok"] else _trimmed(track, flight, result.outliers)
            if trimmed is None:
                break
            result, flight = _fit(track, trimmed, scenario, noise, shared), trimmed
        if flight is not original:
            result.notes.append(
                f"{flight.first - original.first} leading and {original.last - flight.last} trailing outlying samples "
                "trimmed (the contacts lie further in) and fitted again"
            )
        results.append(result)
        rows.append(_row(number, int(track.period[flight.first]), flight, result, time.perf_counter() - began))
    return rows, results


def _fit(track: BallTrack, flight: Flight, scenario: Scenario, noise: float, shared):
    span = slice(flight.first, flight.last + 1)
    problem = TrajectoryFit(
        scenario,
        Observations(track.t[span], track.position[span]),
        noise=noise,
        start=flight.start,
        kick_window=flight.kick_window,
        landing_window=flight.landing_window,
        model=shared,
    )
    return problem.solve()


def _trimmed(track: BallTrack, flight: Flight, outliers: np.ndarray) -> Flight | None:
    """The flight without a leading or trailing run of :data:`TRIM_RUN` or more outliers (None: nothing to trim).

    Such a run means the samples next to the contact do not follow the flight (the ball was
    still on the foot, already bouncing, or the provider smoothed across the contact). The
    kick window then reaches from where it was to the new first sample (the landing window
    likewise), so the fit still finds the kick where the flight meets the ground.
    """
    lead = int(np.argmin(outliers)) if not outliers.all() else len(outliers)
    trail = int(np.argmin(outliers[::-1])) if not outliers.all() else len(outliers)
    lead, trail = (lead if lead >= TRIM_RUN else 0), (trail if trail >= TRIM_RUN else 0)
    if not (lead or trail) or len(outliers) - lead - trail < MIN_FLIGHT_SAMPLES:
        return None
    t, first, last = track.t, flight.first + lead, flight.last - trail
    kick_window = (flight.kick_window[0], float(t[first])) if lead else flight.kick_window
    landing_window = (float(t[last]), flight.landing_window[1]) if trail else flight.landing_window
    start = flight.start if not lead or not track.has_height else ("ground" if track.position[first, 1] < GROUND_START_HEIGHT else "air")
    end = flight.end if not trail or not track.has_height else ("touchdown" if track.position[last, 1] < GROUND_START_HEIGHT else "contact")
    return Flight(first, last, kick_window, landing_window, start, end, flight.event, flight.reason)


def _row(number: int, period: int, flight: Flight, result, elapsed: float) -> dict:
    kick = result.kick

    def error(name: str) -> float:
        return result.estimate(name)[1] if name in result.names else math.nan

    landing = result.landing
    return {
        "kick": number,
        "event": flight.event,
        "period": period,
        "t_kick": kick["t_kick"],
        "x": kick["position"][0],
        "z": kick["position"][2],
        "start": result.start,
        "v0": kick["v0"],
        "v0_se": error("v0"),
        "theta": kick["theta"],
        "theta_se": error("theta"),
        "beta": kick["beta"],
        "beta_se": error("beta"),
        "wx": kick["spin"][0],
        "wx_se": error("wx"),
        "wy": kick["spin"][1],
        "wy_se": error("wy"),
        "wz": kick["spin"][2],
        "wz_se": error("wz"),
        "drag_scale": kick["drag_scale"],
        "drag_scale_se": error("drag_scale"),
        "landing_t": landing["t"] if landing else math.nan,
        "landing_x": landing["position"][0] if landing else math.nan,
        "landing_z": landing["position"][2] if landing else math.nan,
        "end": flight.end,
        "samples": flight.last - flight.first + 1,
        "dimension": result.dimension,
        "residual_rms_m": result.residual_rms,
        "outliers": int(np.count_nonzero(result.outliers)),
        "not_identifiable": " ".join(name for name in result.names if not result.identifiable[name]),
        "decision": flight.reason,
        "quality": "ok" if result.quality["ok"] else "flagged",
        "reasons": "; ".join(result.quality["reasons"]),
        "fit_time_s": elapsed,
    }


def write_table(rows: Sequence[dict], stem: str | Path) -> list[Path]:
    """Write the kick table as ``stem.csv``, ``stem.json`` and, when pyarrow is installed, ``stem.parquet``."""
    stem = Path(stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    written = [stem.with_suffix(".csv"), stem.with_suffix(".json")]
    with written[0].open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=KICK_COLUMNS)
        writer.writeheader()
        writer.writerows(rows)
    written[1].write_text(json.dumps([_jsonable(row) for row in rows], indent=1) + "\n")
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return written
    table = pa.table({name: [row[name] for row in rows] for name in KICK_COLUMNS})
    pq.write_table(table, stem.with_suffix(".parquet"))
    return written + [stem.with_suffix(".parquet")]


def _jsonable(row: dict) -> dict:
    return {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in row.items()}


@dataclass(frozen=True)
class SyntheticKick:
    """A known kick for :func:`synthetic_track`.

    Attributes
    ----------
    t : float
        Kick time (s).
    v0 : float
        Launch speed (m/s).
    theta, beta : float
        Elevation and orientation (degrees).
    spin : tuple of float
        Launch spin (rad/s).
    """

    t: float
    v0: float
    theta: float
    beta: float
    spin: tuple[float, float, float] = (0.0, 0.0, 0.0)


def synthetic_track(
    kicks: Sequence[SyntheticKick],
    duration: float,
    rate: float = 50.0,
    noise: float = 0.02,
    glitches: int = 0,
    seed: int = 0,
    height: bool = True,
    scenario: Scenario | None = None,
) -> tuple[BallTrack, list[dict]]:
    """A ball track made by the exact-event simulator from known kicks, sampled and blurred like a camera system.

    The ball rests at the centre spot until the first kick; each kick is taken
    from wherever the previous one left the ball on the ground (it must be
    rolling or resting there, not flying) and flies, bounces and rolls on the
    scenario's ground until the next.

    Parameters
    ----------
    kicks : sequence of SyntheticKick
        In time order.
    duration : float
        Length of the track (s).
    rate : float
        Samples per second (Hz); the first sample is half a step after t = 0.
    noise : float
        Gaussian noise on every coordinate (m).
    glitches : int
        Samples displaced by 0.2-0.3 m horizontally (tracking glitches).
    seed : int
        Seed of the noise and the glitches.
    height : bool
        Keep the heights (False: a ground-projected track).
    scenario : Scenario or None
        Ball, air and ground; default the project's, on grass.

    Returns
    -------
    track : BallTrack
    truth : list of dict
        Per kick: ``t_kick``, ``position`` (m), ``v0``, ``theta``, ``beta``, ``spin``.
    """
    from soccer_casadi.model.hybrid import HybridModel
    from soccer_casadi.model.physics.kick import velocity_components
    from soccer_casadi.optimal.problem import position_at
    from soccer_casadi.simulation.simulator import Simulator

    simulator = Simulator(HybridModel(scenario if scenario is not None else Scenario()))
    t = (np.arange(int(duration * rate)) + 0.5) / rate
    position = np.zeros((len(t), 3))
    truth, place = [], np.zeros(3)
    ends = [k.t for k in kicks[1:]] + [duration]
    for kick, end in zip(kicks, ends):
        velocity = velocity_components(kick.v0, math.radians(kick.theta), math.radians(kick.beta))
        flight = simulator.run(x0=np.r_[place, velocity, kick.spin], t_end=end - kick.t, dt=0.005)
        after = (t >= kick.t) & (t < end)
        position[after] = [position_at(flight, ti - kick.t) for ti in t[after]]
        truth.append({"t_kick": kick.t, "position": place.tolist(), "v0": kick.v0, "theta": kick.theta, "beta": kick.beta, "spin": list(kick.spin)})
        place = position_at(flight, end - kick.t)
        if place[1] > 0.05:
            raise ParameterError(f"the kick at {end:g} s would find the ball {place[1]:.2f} m in the air; space the kicks out")
        place[1] = 0.0
    rng = np.random.default_rng(seed)
    position = position + rng.normal(0.0, noise, position.shape)
    for i in rng.choice(len(t), size=glitches, replace=False):
        angle = rng.uniform(0, 2 * math.pi)
        position[i, [0, 2]] += rng.uniform(0.2, 0.3) * np.array([math.cos(angle), math.sin(angle)])
    if not height:
        position[:, 1] = np.nan
    return BallTrack(t, position, np.ones(len(t), dtype=int), f"synthetic:{len(kicks)} kicks"), truth
