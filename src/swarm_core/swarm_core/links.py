# Copyright 2026 swarm_clf developers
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

"""Imperfect links between the robots and the controller, in lockstep (pure NumPy).

Two directions, each with its own settings (`LinkConfig`):

- the uplink (`PoseLink`, robots -> controller): every sample each robot's pose is
  measured with Gaussian noise (std `pose_noise` m on x and y, `heading_noise` rad on
  theta), and arrives `pose_delay` samples later unless lost (probability `pose_loss`,
  per robot and sample); a lost pose leaves the controller's previous pose of that
  robot. Until a robot's first pose arrives the controller knows nothing of it;
- the downlink (`BitLink`, controller -> robots): the bits decided at sample k are
  applied from sample k + `bit_delay` unless lost (probability `bit_loss`, per robot
  and sample); a lost bit, or no decision, leaves the robot's previous bit (initially
  mode 0, as the simulator's robots).

`Compensator` is the delay-compensating variant of the laws: the controller predicts
each robot's pose forward through the bits it has already sent (`dynamics.step_unchecked`,
assuming they all arrived): a pose measured at k - pose_delay is advanced to k, a robot
whose pose was lost is advanced from its previous estimate, and the whole set is then
advanced by the bit_delay samples whose bits are in flight, to the sample at which the
new bits will act. The law decides on that prediction.

Step order of one sample k (`Links`, as `rollout` uses it): the uplink delivers what the
controller holds, the compensator (if on) predicts, the law decides (only once every
robot's pose has arrived at least once), the downlink delivers the bits the robots
apply from k to k + 1. With every setting at its default, the controller sees the true
poses and the robots apply its bits at once: the ideal loop, bit for bit.

Deterministic from a seed: run b of a batch (lead shape (B,)) uses seed + b, a single
run (lead shape ()) the seed itself, and each random stream (noise, pose loss, bit loss)
has its own generator (numpy default_rng of [seed + b, stream]), drawn once per sample
while its setting is non-zero: the same seed gives the same run, changing one setting
leaves the other streams' draws unchanged, and a higher loss rate loses a superset of
the messages of a lower one.
"""

from __future__ import annotations

from collections import deque
import dataclasses
from typing import Any, Mapping, NamedTuple

import numpy as np
from swarm_core.dynamics import step_unchecked
from swarm_core.params import SwarmClfError, SwarmParams

__all__ = ['BitLink', 'Compensator', 'LINK_FIELDS', 'LINK_INFO', 'LinkConfig', 'LinkFieldInfo',
           'Links', 'PoseLink']

#: Stream ids of the random generators: (seed + b, stream).
_NOISE, _POSE_LOSS, _BIT_LOSS = 0, 1, 2

#: Samples drawn per generator call (fixed, so draws never depend on the run length).
_CHUNK = 256


class LinkFieldInfo(NamedTuple):
    """Description of one `LinkConfig` field, for the controller's ROS parameter.

    The one place each link setting is described: the controller's parameter table
    (`swarm_clf_controller.specs`) is built from it, and the parameter file's values and
    units are checked against it.

    Attributes:
        parameter: The controller's ROS parameter name (``link_seed`` for `seed`).
        description: Its description, as ``ros2 param describe`` and --help show it.
        unit: SI unit, or '' (a count of samples says ``samples``).
        low: Lower bound of the parameter, or None.
        high: Upper bound of the parameter (narrower than the validator's), or None.

    """

    parameter: str
    description: str
    unit: str
    low: float | None
    high: float | None


def _field(default: Any, unit: str, low: float | None, high: float | None, description: str,
           parameter: str = '') -> Any:
    """Return a LinkConfig field with its default and its `LinkFieldInfo` as metadata.

    The parameter is named as the field unless `parameter` names it.
    """
    info = LinkFieldInfo(parameter, description, unit, low, high)
    return dataclasses.field(default=default, metadata={'info': info})


@dataclasses.dataclass(frozen=True)
class LinkConfig:
    """Settings of both link directions (defaults: an ideal link).

    Attributes:
        pose_delay: Uplink delay, samples (>= 0).
        bit_delay: Downlink delay, samples (>= 0).
        pose_loss: Probability that a robot's pose of a sample is lost, in [0, 1).
        bit_loss: Probability that a robot's bit of a sample is lost, in [0, 1).
        pose_noise: Std of the measured x and y, m (>= 0).
        heading_noise: Std of the measured theta, rad (>= 0).
        compensate: Predict the poses through the bits already sent (`Compensator`).
        seed: Seed of the random streams (>= 0); run b of a batch uses seed + b.

    """

    pose_delay: int = _field(0, 'samples', 0, 1000,
                             'Imperfect link: poses reach the law this many samples late')
    bit_delay: int = _field(0, 'samples', 0, 1000,
                            'Imperfect link: bits reach the robots this many samples late')
    pose_loss: float = _field(0.0, '', 0.0, 0.999,
                              "Imperfect link: probability that a robot's pose of a sample is "
                              'lost (the law keeps its previous one)')
    bit_loss: float = _field(0.0, '', 0.0, 0.999,
                             "Imperfect link: probability that a robot's bit of a sample is "
                             'lost (the robot keeps its previous one)')
    pose_noise: float = _field(0.0, 'm', 0.0, 10.0,
                               'Imperfect link: std of the noise on the measured x and y [m]')
    heading_noise: float = _field(0.0, 'rad', 0.0, 10.0,
                                  'Imperfect link: std of the noise on the measured heading '
                                  '[rad]')
    compensate: bool = _field(False, '', None, None,
                              'Predict the poses forward through the bits already sent, '
                              'against the delays (swarm_core.links.Compensator)')
    seed: int = _field(0, '', 0, 2**31 - 1,
                       "Seed of the links' random losses and noise (lockstep runs are "
                       'deterministic from it)', parameter='link_seed')

    def __post_init__(self) -> None:
        """Validate every field.

        Raises:
            SwarmClfError: Naming the field, its value and the allowed range.

        """
        for name in ('pose_delay', 'bit_delay', 'seed'):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) \
                    or value < 0:
                raise SwarmClfError(name, value, 'an integer >= 0')
        for name in ('pose_loss', 'bit_loss'):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)) \
                    or not 0.0 <= value < 1.0:
                raise SwarmClfError(name, value, '0 <= p < 1 (probability per message)')
        for name in ('pose_noise', 'heading_noise'):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)) \
                    or not (np.isfinite(value) and value >= 0.0):
                raise SwarmClfError(name, value, 'a finite std >= 0')
        if not isinstance(self.compensate, (bool, np.bool_)):
            raise SwarmClfError('compensate', self.compensate, 'true or false')

    @property
    def ideal(self) -> bool:
        """Return whether the link changes nothing (no delay, loss, noise, compensation)."""
        return (self.pose_delay == self.bit_delay == 0 and self.pose_loss == 0.0
                and self.bit_loss == 0.0 and self.pose_noise == 0.0
                and self.heading_noise == 0.0 and not self.compensate)

    def replace(self, **changes: Any) -> LinkConfig:
        """Return a copy with some fields changed (validated)."""
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """Return the fields as a JSON-ready dict."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}

    @classmethod
    def from_dict(cls, values: dict[str, Any]) -> LinkConfig:
        """Build from a dict of fields (unknown keys are an error).

        Raises:
            SwarmClfError: For an unknown key or an invalid value.

        """
        unknown = set(values) - set(LINK_FIELDS)
        if unknown:
            raise SwarmClfError('link setting', sorted(unknown)[0],
                                'one of ' + ', '.join(LINK_FIELDS))
        return cls(**values)

    def to_parameters(self) -> dict[str, Any]:
        """Return the fields as the controller's ROS parameters (`LinkFieldInfo.parameter`)."""
        return {LINK_INFO[name].parameter: _plain(getattr(self, name)) for name in LINK_FIELDS}

    @classmethod
    def from_parameters(cls, values: Mapping[str, Any]) -> LinkConfig:
        """Build from the controller's ROS parameters (other keys are ignored).

        Raises:
            KeyError: A link parameter is missing.
            SwarmClfError: For an invalid value.

        """
        return cls(**{name: values[LINK_INFO[name].parameter] for name in LINK_FIELDS})


#: Field names of LinkConfig.
LINK_FIELDS = tuple(f.name for f in dataclasses.fields(LinkConfig))

#: Each field's `LinkFieldInfo`, by field name.
LINK_INFO: dict[str, LinkFieldInfo] = {
    f.name: f.metadata['info']._replace(parameter=f.metadata['info'].parameter or f.name)
    for f in dataclasses.fields(LinkConfig)}


def _plain(value: Any) -> Any:
    """Return a NumPy scalar as the Python int, float or bool a ROS parameter takes."""
    return value.item() if isinstance(value, np.generic) else value


def _seeds(seed: int, lead: tuple[int, ...]) -> list[int]:
    return [seed] if lead == () else [seed + b for b in range(lead[0])]


class _Stream:
    """Per-run random draws of one stream, one sample at a time, as (B, ...) arrays."""

    def __init__(self, seeds: list[int], stream: int, shape: tuple[int, ...],
                 normal: bool) -> None:
        self._rngs = [np.random.default_rng([s, stream]) for s in seeds]
        self._shape = shape
        self._normal = normal
        self._buffer = np.empty((0, len(seeds)) + shape)
        self._next = 0

    def draw(self) -> np.ndarray:
        if self._next == len(self._buffer):
            size = (_CHUNK,) + self._shape
            parts = [r.standard_normal(size) if self._normal else r.random(size)
                     for r in self._rngs]
            self._buffer = np.stack(parts, axis=1)
            self._next = 0
        out: np.ndarray = self._buffer[self._next]
        self._next += 1
        return out


def _check_lead(lead: tuple[int, ...], n: int) -> tuple[int, ...]:
    lead = tuple(int(x) for x in lead)
    if len(lead) > 1 or (lead and lead[0] < 1) or n < 1:
        raise SwarmClfError('link shape', lead + (n,), '(N,) or (B, N) with B, N >= 1')
    return lead


class PoseLink:
    """The uplink: noisy, delayed, lossy poses; what the controller holds, per sample.

    Args:
        config: Link settings (pose_delay, pose_loss, pose_noise, heading_noise, seed).
        lead: () for one run, (B,) for a batch.
        n: Number of robots N.

    """

    def __init__(self, config: LinkConfig, lead: tuple[int, ...], n: int) -> None:
        self.lead = _check_lead(lead, n)
        self.config = config
        seeds = _seeds(config.seed, self.lead)
        b = len(seeds)
        self._noise = _Stream(seeds, _NOISE, (n, 3), True)
        self._loss = _Stream(seeds, _POSE_LOSS, (n,), False)
        self._sigma = np.array([config.pose_noise, config.pose_noise, config.heading_noise])
        self._flight: deque[np.ndarray] = deque()
        #: The controller's poses (B, N, 3) (NaN until a robot's first pose arrives).
        self.view = np.full((b, n, 3), np.nan)
        #: Robots of which a pose has arrived, (B, N).
        self.known = np.zeros((b, n), dtype=np.bool_)

    def transmit(self, poses: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Measure the true poses of this sample and deliver what arrives.

        Args:
            poses: True poses, lead + (N, 3).

        Returns:
            (view, arrived): the controller's poses lead + (N, 3) after this sample's
            arrivals (a copy; NaN for robots never heard from), and lead + (N,) bool,
            the robots whose pose measured pose_delay samples ago arrived now.

        """
        flat = np.asarray(poses, dtype=np.float64).reshape(self.view.shape)
        if self._sigma.any():
            measured = flat + self._sigma * self._noise.draw()
        else:
            measured = flat.copy()
        lost = (self._loss.draw() < self.config.pose_loss if self.config.pose_loss
                else np.zeros(self.known.shape, dtype=np.bool_))
        self._flight.append(measured)
        arrived = np.zeros(self.known.shape, dtype=np.bool_)
        if len(self._flight) > self.config.pose_delay:
            message = self._flight.popleft()
            arrived = ~lost
            self.view = np.where(arrived[..., None], message, self.view)
            self.known |= arrived
        return (self.view.reshape(self.lead + self.view.shape[1:]).copy(),
                arrived.reshape(self.lead + arrived.shape[1:]))


class BitLink:
    """The downlink: delayed, lossy bits; what each robot applies, per sample.

    Args:
        config: Link settings (bit_delay, bit_loss, seed).
        lead: () for one run, (B,) for a batch.
        n: Number of robots N.

    """

    def __init__(self, config: LinkConfig, lead: tuple[int, ...], n: int) -> None:
        self.lead = _check_lead(lead, n)
        self.config = config
        seeds = _seeds(config.seed, self.lead)
        self._loss = _Stream(seeds, _BIT_LOSS, (n,), False)
        self._flight: deque[tuple[np.ndarray, np.ndarray]] = deque()
        #: The bits the robots apply, (B, N) (B = 1 for one run; initially mode 0).
        self.applied = np.zeros((len(seeds), n), dtype=np.bool_)
        #: Robots that received a bit at the last sample, (B, N) (B = 1 for one run).
        self.delivered = np.zeros((len(seeds), n), dtype=np.bool_)

    def transmit(self, sigma: np.ndarray, sent: np.ndarray | bool = True) -> np.ndarray:
        """Send this sample's decision and return the bits the robots apply now.

        Args:
            sigma: Decided bits, lead + (N,).
            sent: lead bool: whether a decision was sent at all (False: no message).

        Returns:
            lead + (N,) bool: each robot's bit from this sample to the next (a copy).

        """
        sigma = np.asarray(sigma, dtype=np.bool_).reshape(self.applied.shape)
        sent = np.broadcast_to(np.asarray(sent, dtype=np.bool_),
                               self.lead).reshape(-1)
        lost = (self._loss.draw() < self.config.bit_loss if self.config.bit_loss
                else np.zeros(self.applied.shape, dtype=np.bool_))
        self._flight.append((sigma.copy(), sent.copy()))
        self.delivered = np.zeros(self.applied.shape, dtype=np.bool_)
        if len(self._flight) > self.config.bit_delay:
            bits, was_sent = self._flight.popleft()
            self.delivered = was_sent[:, None] & ~lost
            self.applied = np.where(self.delivered, bits, self.applied)
        return self.applied.reshape(self.lead + self.applied.shape[1:]).copy()


class Compensator:
    """Predicts the poses at the sample the next bits act, through the bits sent.

    The controller's belief of the bit each robot applies at sample t is the bits it
    decided at t - bit_delay (its previous belief where it sent nothing); losses are
    unknown to it.

    Args:
        params: Robot parameters (the model it predicts with).
        config: Link settings (pose_delay, bit_delay).
        lead: () for one run, (B,) for a batch.
        n: Number of robots N.

    """

    def __init__(self, params: SwarmParams, config: LinkConfig, lead: tuple[int, ...],
                 n: int) -> None:
        self.lead = _check_lead(lead, n)
        self.params = params
        self.config = config
        b = 1 if self.lead == () else self.lead[0]
        self._length = config.pose_delay + config.bit_delay + 1
        self._believed = np.zeros((self._length, b, n), dtype=np.bool_)
        self._k = 0
        #: Estimated poses at the current sample, (B, N, 3) (NaN: never heard from).
        self.estimate = np.full((b, n, 3), np.nan)

    def _bits(self, t: int) -> np.ndarray:
        if t < 0:
            return np.zeros(self._believed.shape[1:], dtype=np.bool_)
        bits: np.ndarray = self._believed[t % self._length]
        return bits

    def predict(self, view: np.ndarray, arrived: np.ndarray) -> np.ndarray:
        """Advance the estimate to this sample and predict bit_delay samples ahead.

        Args:
            view: The controller's poses lead + (N, 3) (from `PoseLink.transmit`).
            arrived: lead + (N,): robots whose pose (measured pose_delay samples ago)
                arrived at this sample.

        Returns:
            lead + (N, 3): the predicted poses at sample k + bit_delay.

        """
        k = self._k
        view = np.asarray(view, dtype=np.float64).reshape(self.estimate.shape)
        arrived = np.asarray(arrived, dtype=np.bool_).reshape(self.estimate.shape[:-1])
        if k > 0:
            self.estimate = step_unchecked(self.estimate, self._bits(k - 1), self.params)
        fresh = view
        for t in range(k - self.config.pose_delay, k):
            fresh = step_unchecked(fresh, self._bits(t), self.params)
        self.estimate = np.where(arrived[..., None], fresh, self.estimate)
        ahead = self.estimate
        for t in range(k, k + self.config.bit_delay):
            ahead = step_unchecked(ahead, self._bits(t), self.params)
        return ahead.reshape(self.lead + ahead.shape[1:])

    def record(self, sigma: np.ndarray, sent: np.ndarray | bool = True) -> None:
        """Record this sample's decision (acting from k + bit_delay) and end the sample.

        Args:
            sigma: Decided bits, lead + (N,).
            sent: lead bool: whether a decision was sent.

        """
        k = self._k
        sigma = np.asarray(sigma, dtype=np.bool_).reshape(self._believed.shape[1:])
        sent = np.broadcast_to(np.asarray(sent, dtype=np.bool_), self.lead).reshape(-1)
        t = k + self.config.bit_delay
        self._believed[t % self._length] = np.where(sent[:, None], sigma, self._bits(t - 1))
        self._k = k + 1


class Links:
    """Both directions and the compensator for one loop (a run, or a batch of runs).

    Args:
        config: Link settings.
        params: Robot parameters (for the compensator).
        lead: () for one run, (B,) for a batch.
        n: Number of robots N.

    """

    def __init__(self, config: LinkConfig, params: SwarmParams, lead: tuple[int, ...],
                 n: int) -> None:
        if not isinstance(config, LinkConfig):
            raise SwarmClfError('links', config, 'a swarm_core.links.LinkConfig')
        self.config = config
        self.lead = _check_lead(lead, n)
        self.uplink = PoseLink(config, self.lead, n)
        self.downlink = BitLink(config, self.lead, n)
        self.compensator = Compensator(params, config, self.lead, n) \
            if config.compensate else None

    def poses_for_decision(self, poses: np.ndarray, observe: Any = None
                           ) -> tuple[np.ndarray, np.ndarray | bool]:
        """Deliver this sample's poses; return what the law decides on and where it may.

        Args:
            poses: True poses, lead + (N, 3).
            observe: Map applied to the poses the controller holds before it predicts
                (e.g. `geometry.transmit_poses`), or None.

        Returns:
            (poses, ready): the poses the law sees, lead + (N, 3), and lead bool: runs
            in which every robot's pose has arrived at least once (the law decides only
            there).

        """
        view, arrived = self.uplink.transmit(poses)
        if observe is not None:
            view = observe(view)
        if self.compensator is not None:
            view = self.compensator.predict(view, arrived)
        ready = np.asarray(self.uplink.known.all(axis=-1))
        return view, (bool(ready[0]) if self.lead == () else ready)

    def bits_to_apply(self, sigma: np.ndarray, sent: np.ndarray | bool) -> np.ndarray:
        """Send this sample's decision; return the bits the robots apply, lead + (N,)."""
        if self.compensator is not None:
            self.compensator.record(sigma, sent)
        return self.downlink.transmit(sigma, sent)
