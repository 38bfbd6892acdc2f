"""The channel table: every result channel with its stable number, names, unit and FMU variable.

The table lives in ``kcengine/channels.csv`` (one row per channel) and nowhere else. Numbers are
stable and 1-based, so ``get_channel(57)`` always means the same thing; they are grouped with gaps
for later additions:

========  ==============================================================================
1-29      FL corner: 1-3 wheel-centre x/y/z, 4-7 toe/camber/steer/spin, 8-13 pad Fx..Mz,
          14-16 wheel travel, spring length, spring force, 17-18 contact-point x/y,
          19-22 free, 23-26 set-up values (wheel-centre x/y/z, Fz), 27-29 free
31-59     FR corner, same layout (FL number + 30)
61-89     RL corner (FL number + 60)
91-119    RR corner (FL number + 90)
121-130   body and table (z, roll, pitch)
131-140   steering (handwheel angle, rack travel)
141-150   solver and status (iterations, residual, set-up locked, ground-axes origin)
151-159   FL steering axis and strut (the corner block is full): 151 caster, 152 KPI, 153 scrub
          radius, 154 trail, 155 damper length, 156-159 free
161-169   FR, same layout (FL number + 10); the twist-beam rear has no steering axis or damper
171-200   bushing deflections (FL, FR LCA front and rear; RL, RR trailing-arm pivot)
201-306   geometry, recorded on request only (``on_request``): the pose of each rigid body, 6 channels
          each in blocks of 10 (201 vehicle axes in ground axes, 211 body, 221-251 the wheel
          carriers, 261-271 the LCAs, 281-291 the anti-roll bar halves, 301 the rack)
========  ==============================================================================

A channel's value in its unit is the FMU's SI value times ``scale`` (1000 for m -> mm, 180/pi for
rad -> deg). ``setup_variable`` names the FMU variable that holds the channel's set-up offset (same
scale). ``on_request`` marks the channels a run records only when asked (``geometry=True``): every
other run records exactly the others. ``relative_to_setup`` says whether the channel reads zero at set-up (wheel-centre
displacement) or is absolute (pad Fz, whose set-up offset is the static load).

Descriptions have one source each. A channel that records an FMU variable as it is leaves its
description cell blank and takes the variable's description from the variable table: from the FMU's
``modelDescription.xml`` when a rig is open (:meth:`ChannelTable.described_by`), else from
:func:`kcengine.variables.default_catalog` (the checkout's ``fmu/variables.csv``, or the copy
installed with kcengine). Only a channel whose meaning differs from its variable's keeps a
description of its own in ``channels.csv`` (``own_description``).
"""

from __future__ import annotations

import csv
import dataclasses
import difflib
import logging
import math
import re
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, replace
from functools import lru_cache
from importlib import resources
from numbers import Integral
from typing import TYPE_CHECKING

from .errors import ChannelError
from .variables import Variable, VariableCatalog, default_catalog

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["CHANNELS", "Channel", "ChannelTable", "channel_table", "load_channel_table", "parse_scale"]

_SCALE_RE = re.compile(r"^\s*([0-9.eE+-]+|pi)\s*(?:/\s*([0-9.eE+-]+|pi)\s*)?$")


def parse_scale(text: str) -> float:
    """Parse a scale as written in channels.csv: a number, ``pi`` or ``a/b`` of those (``180/pi``)."""
    match = _SCALE_RE.match(text)
    if not match:
        raise ValueError(f"scale {text!r}: expected a number, 'pi' or 'a/b' (e.g. 180/pi)")

    def term(t: str) -> float:
        return math.pi if t == "pi" else float(t)

    num = term(match.group(1))
    den = term(match.group(2)) if match.group(2) else 1.0
    value = num / den
    if not math.isfinite(value) or value == 0.0:
        raise ValueError(f"scale {text!r}: expected a finite non-zero value")
    return value


@dataclass(frozen=True)
class Channel:
    """One result channel (a row of channels.csv)."""

    number: int
    name: str
    rig_name: str
    unit: str
    fmu_variable: str
    scale: float
    setup_variable: str
    relative_to_setup: bool
    kind: str
    # Documentation, not identity: a rig's channels carry its FMU's descriptions, which an older
    # build may word differently, and must still equal the table's channels.
    description: str = dataclasses.field(default="", compare=False)
    own_description: bool = dataclasses.field(default=False, compare=False)
    """True when ``description`` is the channel's own (from channels.csv), not its variable's."""
    on_request: bool = False
    """True for a channel recorded only when a run asks for it (the geometry group: ``geometry=True``);
    False for one every run records."""

    @property
    def label(self) -> str:
        """Name with unit, as used for DataFrame columns: ``FL toe [deg]``."""
        return f"{self.name} [{self.unit}]"

    @property
    def corner(self) -> str | None:
        """FL, FR, RL or RR for a corner channel, else None."""
        head = self.fmu_variable.split(".", 1)[0]
        return head if head in ("FL", "FR", "RL", "RR") else None


class ChannelTable(Sequence[Channel]):
    """The channels in number order, looked up by number, name, rig-style name or FMU variable."""

    def __init__(self, channels: Iterable[Channel], source: str = "") -> None:
        self._channels = tuple(sorted(channels, key=lambda c: c.number))
        self.source = source
        self._by_number: dict[int, Channel] = {}
        self._by_key: dict[str, Channel] = {}
        self._by_folded: dict[str, Channel] = {}
        for ch in self._channels:
            if ch.number < 1:
                raise ValueError(f"{source}: channel {ch.name!r}: number {ch.number} is not >= 1")
            if ch.number in self._by_number:
                raise ValueError(
                    f"{source}: channel number {ch.number} used twice "
                    f"({self._by_number[ch.number].name!r} and {ch.name!r})"
                )
            self._by_number[ch.number] = ch
            for field, key in (
                ("name", ch.name),
                ("rig_name", ch.rig_name),
                ("fmu_variable", ch.fmu_variable),
            ):
                other = self._by_key.get(key)
                if other is not None and other is not ch:
                    raise ValueError(
                        f"{source}: {field} {key!r} of channel {ch.number} is already used by channel {other.number}"
                    )
                self._by_key[key] = ch
                self._by_folded.setdefault(key.casefold(), ch)

    def __getitem__(self, index):  # type: ignore[override]
        return self._channels[index]

    def __len__(self) -> int:
        return len(self._channels)

    def __iter__(self) -> Iterator[Channel]:
        return iter(self._channels)

    def __repr__(self) -> str:
        return f"ChannelTable({len(self)} channels)"

    @property
    def numbers(self) -> tuple[int, ...]:
        return tuple(ch.number for ch in self._channels)

    def recorded(self, geometry: bool = False) -> tuple[Channel, ...]:
        """The channels a run records: every channel but the on-request ones, or with ``geometry``
        every channel."""
        return self._channels if geometry else tuple(ch for ch in self._channels if not ch.on_request)

    def lookup(self, query: int | str | Channel) -> Channel:
        """Find a channel by number, name, rig-style name or FMU variable name.

        Names match exactly first, then ignoring case. Raises :class:`ChannelError` with close
        matches if nothing fits.
        """
        if isinstance(query, Channel):
            found = self._by_number.get(query.number)
            if found == query:
                return found
            raise ChannelError(query.name, self._suggest(query.name))
        if isinstance(query, Integral) and not isinstance(query, bool):
            found = self._by_number.get(int(query))
            if found is None:
                near = sorted(self._by_number, key=lambda n: abs(n - int(query)))[:3]
                raise ChannelError(query, [f"{n} ({self._by_number[n].name})" for n in near])
            return found
        if isinstance(query, str):
            text = query.strip()
            found = self._by_key.get(text) or self._by_folded.get(text.casefold())
            if found is None and text.isdigit():
                return self.lookup(int(text))
            if found is None:
                raise ChannelError(query, self._suggest(text))
            return found
        raise ChannelError(query, ())

    def __contains__(self, query: object) -> bool:
        try:
            self.lookup(query)  # type: ignore[arg-type]
        except ChannelError:
            return False
        return True

    def _suggest(self, text: str) -> list[str]:
        keys = list(self._by_key)
        folded = {k.casefold(): k for k in keys}
        hits = difflib.get_close_matches(text.casefold(), list(folded), n=5, cutoff=0.6)
        out: list[str] = []
        for hit in hits:
            ch = self._by_key[folded[hit]]
            label = f"{folded[hit]!r} ({ch.number})"
            if label not in out:
                out.append(label)
        return out

    def described_by(self, variables: Mapping[str, Variable]) -> ChannelTable:
        """The table with each channel that has no description of its own described by its variable
        in ``variables`` (e.g. a rig's catalog from its FMU's modelDescription.xml)."""
        return ChannelTable((_described(ch, variables) for ch in self._channels), source=self.source)

    def to_dataframe(self) -> pd.DataFrame:
        """The table as a DataFrame indexed by channel number."""
        import pandas as pd

        frame = pd.DataFrame(
            [
                {
                    "number": ch.number,
                    "name": ch.name,
                    "rig_name": ch.rig_name,
                    "unit": ch.unit,
                    "fmu_variable": ch.fmu_variable,
                    "scale": ch.scale,
                    "setup_variable": ch.setup_variable,
                    "relative_to_setup": ch.relative_to_setup,
                    "kind": ch.kind,
                    "description": ch.description,
                    "on_request": ch.on_request,
                }
                for ch in self._channels
            ]
        )
        return frame.set_index("number")


def _parse_bool(text: str, where: str) -> bool:
    value = text.strip().lower()
    if value in ("yes", "true", "1"):
        return True
    if value in ("no", "false", "0", ""):
        return False
    raise ValueError(f"{where}: expected yes or no, got {text!r}")


def _described(ch: Channel, variables: Mapping[str, Variable] | None) -> Channel:
    if ch.own_description or variables is None:
        return ch
    var = variables.get(ch.fmu_variable)
    return replace(ch, description=var.description if var is not None else "")


def load_channel_table(
    text: str, source: str = "channels.csv", variables: Mapping[str, Variable] | None = None
) -> ChannelTable:
    """Parse channel-table CSV text (comment lines start with '#'); a blank description is the
    description of the channel's variable in ``variables`` ('' without them)."""
    lines = [line for line in text.splitlines() if line.strip() and not line.lstrip().startswith("#")]
    channels: list[Channel] = []
    for row in csv.DictReader(lines):
        where = f"{source}: channel {row.get('number')!r}"
        try:
            number = int(row["number"])
        except ValueError as exc:
            raise ValueError(f"{where}: number is not an integer") from exc
        kind = row["kind"].strip()
        if kind not in ("continuous", "discrete"):
            raise ValueError(f"{where}: kind must be continuous or discrete, got {kind!r}")
        try:
            scale = parse_scale(row["scale"])
        except ValueError as exc:
            raise ValueError(f"{where}: {exc}") from exc
        channels.append(
            Channel(
                number=number,
                name=row["name"].strip(),
                rig_name=row["rig_name"].strip(),
                unit=row["unit"].strip(),
                fmu_variable=row["fmu_variable"].strip(),
                scale=scale,
                setup_variable=(row.get("setup_variable") or "").strip(),
                relative_to_setup=_parse_bool(row.get("relative_to_setup") or "", where),
                kind=kind,
                description=(row.get("description") or "").strip(),
                own_description=bool((row.get("description") or "").strip()),
                on_request=_parse_bool(row.get("on_request") or "", where),
            )
        )
    return ChannelTable((_described(ch, variables) for ch in channels), source=source)


def _default_variables() -> VariableCatalog | None:
    """The variable table that describes :data:`CHANNELS`; None, with a warning, when the one found
    cannot be read (a broken ``$KCRIG_FMU`` must not stop ``import kcengine``: the rig reports it)."""
    try:
        return default_catalog()
    except Exception as exc:  # noqa: BLE001 -- fmpy raises plain Exception for a bad archive
        logging.getLogger("kcengine").warning("channel descriptions unavailable: %s", exc)
        return None


@lru_cache(maxsize=1)
def _packaged_table() -> ChannelTable:
    text = resources.files("kcengine").joinpath("channels.csv").read_text(encoding="utf-8")
    return load_channel_table(text, source="kcengine/channels.csv", variables=_default_variables())


CHANNELS: ChannelTable = _packaged_table()
"""The channel table shipped with kcengine (loaded from kcengine/channels.csv)."""


def channel_table() -> pd.DataFrame:
    """The channel table as a pandas DataFrame indexed by channel number."""
    return CHANNELS.to_dataframe()
