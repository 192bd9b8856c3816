"""Named state layout of the drive model: which entry of the state vector is which quantity.

Generalised coordinates ``q`` come in a fixed order: the table angle
theta_2 first, then per chain (A, then B in drive.mode 1) the motor/worm
angle phi [rad], the worm's axial displacement z [m] and the small-gear
angle theta_p [rad].  A rigid worm stage keeps only theta_p.  The state
interleaves each coordinate with its rate: ``x = [q_0, v_0, q_1, v_1, ...]``,
so coordinate ``i`` sits at ``x[2 i]`` and its rate at ``x[2 i + 1]``.

The C kernel (``c/drive_kernel.c``) uses the same layout.  Pure
standard library.
"""
from __future__ import annotations

from dataclasses import dataclass

#: Coordinate index of the table angle theta_2.
TABLE = 0


@dataclass(frozen=True)
class ChainLayout:
    """Coordinate indices of one worm chain; ``phi`` and ``z`` are None for a rigid worm stage."""

    phi: int | None
    z: int | None
    pinion: int

    @property
    def base(self) -> int:
        """State index of the chain's first entry (its first coordinate's position)."""
        return 2 * (self.pinion if self.phi is None else self.phi)


@dataclass(frozen=True)
class StateLayout:
    """Coordinates of the table and of every chain, for ``n_chains`` (1 or 2) and rigid or compliant worms."""

    n_chains: int
    rigid: bool

    @property
    def chain_size(self) -> int:
        """Coordinates per chain: 1 (theta_p) for a rigid worm stage, else 3 (phi, z, theta_p)."""
        return 1 if self.rigid else 3

    @property
    def n_coords(self) -> int:
        """Number of generalised coordinates."""
        return 1 + self.n_chains * self.chain_size

    @property
    def n_states(self) -> int:
        """Length of the state vector (coordinates and rates)."""
        return 2 * self.n_coords

    def chain(self, c: int) -> ChainLayout:
        """Coordinates of chain ``c`` (0 = A, 1 = B)."""
        first = 1 + c * self.chain_size
        if self.rigid:
            return ChainLayout(None, None, first)
        return ChainLayout(first, first + 1, first + 2)

    @property
    def chains(self) -> tuple[ChainLayout, ...]:
        """Every chain's coordinates, A first."""
        return tuple(self.chain(c) for c in range(self.n_chains))


def position(coordinate: int) -> int:
    """State index of a coordinate's value."""
    return 2 * coordinate


def rate(coordinate: int) -> int:
    """State index of a coordinate's rate."""
    return 2 * coordinate + 1
