"""Terramechanics: the forces between a rigid wheel and soft soil.

The model is the classical one of planetary-rover terramechanics (Wong, *Theory
of Ground Vehicles*, 4th ed. 2008, ch. 2 and 5; Wong & Reece 1967,
J. Terramechanics 4(1):81–98), for a rigid wheel of radius r and width b
turning at rim speed r·ω while its centre moves at v along the soil surface:

* **Normal stress** σ(θ) on the contact arc, θ measured from the wheel's
  lowest point, positive towards the front, from Bekker's pressure–sinkage law
  p = (k_c/b + k_φ)·zⁿ at the depth z(θ) of the rim below the undisturbed
  surface, in the Wong–Reece distribution: the arc runs from the exit angle
  θ₂ = 0 (soil is plastic, it does not spring back behind the wheel) to the
  entry angle θ₁ = acos(1 − z/r); the front region θ_m ≤ θ ≤ θ₁ carries the
  Bekker stress of its own depth, the rear region 0 ≤ θ < θ_m mirrors it, with
  the angle of maximum stress θ_m = (c₁ + c₂·s)·θ₁ (c₁ = 0.4, c₂ = 0.15:
  Ishigami, Miwa, Nagatani & Yoshida 2007, J. Field Robotics 24(3):233–250).
* **Shear stress** τ(θ) = (c + σ·tan φ)·(1 − exp(−j/K)): Mohr–Coulomb strength
  mobilised by the shear displacement j(θ) = r·[(θ₁ − θ) − (1 − s)(sin θ₁ −
  sin θ)] (Janosi & Hanamoto 1961, in Wong–Reece's form); s = (r·ω − v)/(r·ω)
  is the slip ratio (driving; skidding, (r·ω − v)/v, is negative).  Sideways,
  the same law on the arc's mean sideways displacement r·θ₁·tan β / 2 for a
  slip angle β (after Ishigami et al. 2007).
* **Slip-sinkage** (Lyasko 2010, J. Terramechanics 47(1):21–31): a slipping
  wheel digs soil out from under itself, so its sinkage is the sinkage of
  compression times (1 + s)/(1 − s/2).  Only the compressive part loads the
  soil: the Bekker stress is that of z/(that factor).  No parameter is fitted.
* **Multipass** (Chrono's SCM, Tasora et al. 2021, and Wong's repetitive
  loading): soil compacted to a plastic depth d by an earlier wheel reloads along
  a stiff elastic line, σ = min(Bekker(z), E·(z − d)), so a wheel in a rut is
  carried on a shorter, stiffer arc and sinks only a little further.

Integrated over the arc (``N_ARC`` points, trapezoidal rule):

    F_n = r·b ∫ (σ cos θ + τ sin θ) dθ        normal force, N
    F_t = r·b ∫ (τ cos θ − σ sin θ) dθ        drawbar pull, N
    T   = r²·b ∫ τ dθ                         resistive torque, N·m

`wheel_soil_forces` evaluates it for arrays of wheels at once (numpy only, no
simulator), `equilibrium` finds the sinkage that carries a load, and
`SoilTable` interpolates it for the simulator's inner loop
(`smac_gym.rover.soil_track`), which applies it to the wheels at every physics
step.  `REST_SPEED` and `MAX_SINKAGE` say how it is taken to rest and to deep
sinkage.  The soil presets' parameters are the published ones (`SOIL_PRESETS`
names the sources); ``docs/soil.md`` has the validation.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import sys
from collections import OrderedDict
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from smac_gym.rover.checks import real
from smac_gym.rover.wheel import Wheel

#: Points on the contact arc for the stress integrals.
N_ARC = 48
#: The deepest sinkage the model takes, in wheel radii: a wheel buried to its axle
#: and a radius more (a spinning wheel can dig itself in).  Past one radius the
#: contact arc stays the front quarter of the rim, and the stress under it keeps
#: growing with depth.  Deeper, the soil closes over the rim: the wheel is
#: embedded, and `SoilTracks` (``smac_gym.rover.soil_track``) stalls it.
MAX_SINKAGE = 2.0
#: An embedded wheel's stall (the model's answer past `MAX_SINKAGE`): the soil that
#: closes over the rim holds the wheel centre against moving along the surface and
#: sideways, as a damper that would stop this mass (kg) in one time step (a rate of
#: STALL_MASS / Δt, N·s/m), ramped in over `STALL_RAMP` radii past `MAX_SINKAGE`:
#: the rigid bed under the soil must not become a road for a buried wheel.  It
#: stands for the bulldozing resistance of the soil ahead of the wheel (passive earth
#: pressure over its whole buried depth, Wong 2008 §2.3: hundreds of newtons for these
#: wheels, beyond any thrust they develop), which as a force would chatter when
#: integrated explicitly.  A damper is its stiffest stable form: explicit damping
#: stays stable below 2·mass / Δt, and a wheel with its share of the rover carries
#: more than 1 kg at any time step.
STALL_MASS = 2.0
STALL_RAMP = 0.25
#: Angle of maximum normal stress, θ_m = (c₁ + c₂·|s|)·θ₁ (Ishigami et al. 2007).
THETA_M = (0.4, 0.15)
#: Below this speed (m/s) the contact is treated as coming to rest: the shear
#: fades out linearly with the faster of rim and centre speed, the compaction
#: resistance with the centre's, so a parked wheel feels no force that would
#: set it moving and the slip ratio stays finite.  A slip law is a friction law:
#: its force jumps with the sign of the sliding speed, and integrated
#: explicitly it chatters unless the ramp's slope (about twice the contact's
#: shear strength over this speed) stays below 2·mass / time step: 1200 N·s/m
#: for a wheel's share of the rover (2.5 kg) at 240 Hz, so up to 30 N of shear
#: strength per wheel at 5 cm/s (at 2 cm/s, LETE sand chattered at rest).
REST_SPEED = 0.05


@dataclass(frozen=True)
class Soil:
    """Parameters of a soft soil (SI units).

    Attributes:
        name: a label.
        n: Bekker sinkage exponent (-).
        k_c: cohesive modulus of deformation, N/m^(n+1).
        k_phi: frictional modulus of deformation, N/m^(n+2).
        cohesion: Mohr–Coulomb cohesion c, Pa.
        friction_angle: Mohr–Coulomb internal friction angle φ, degrees.
        shear_modulus: Janosi–Hanamoto shear deformation modulus K, m.
        elastic_modulus: slope E of the unloading/reloading line, Pa/m (2·10⁸,
            as in Chrono's SCM demos: stiff, so a rut keeps its depth).
        damping: vertical damping of the contact, Pa·s/m (3·10⁴, as in
            Chrono's SCM demos): dissipates the wheel's bounce on the soil.
        max_stress_angle: (c₁, c₂) of the angle of maximum normal stress,
            θ_m = (c₁ + c₂·|s|)·θ₁ (default `THETA_M`, Ishigami et al. 2007);
            c₁, c₂ ≥ 0, c₁ + c₂ ≤ 1.
        slip_sinkage: a, the weight of the slip in Lyasko's slip-sinkage ratio
            (1 + a·|s|)/(1 − a·|s|/2) (1: Lyasko's theory; in [0, 1.9]).
        rim_friction_angle: δ, degrees, the friction angle of the shear between a
            smooth rim and the soil (soil on metal), which is lower than the
            soil's internal φ (soil on soil; soil–metal friction is commonly
            one half to three quarters of it); ``None``: φ.  Grousers shear the
            soil on soil at their tips, at φ (`smac_gym.rover.wheel`).
        preconsolidation: p_c, Pa: the pressure the soil bed was compacted to
            before the run (a levelled, pressed sand bed; 0: loose, as
            deposited).  The soil went down the Bekker curve to the plastic depth
            d_c with Bekker(d_c) = p_c (`preconsolidation_depth`) and was levelled
            there: under its surface it reloads along the multipass model's
            stiff elastic line up to p_c, then follows Bekker's law on from d_c,
            as a rut d_c deep that covers the whole bed would.
        source: where the values come from.

    Raises:
        ValueError: a non-physical value (negative moduli, a zero n, k_φ, K or
            E, φ outside (0°, 90°), a negative cohesion or damping).
        TypeError: a value that is not a real number.
    """

    name: str
    n: float
    k_c: float
    k_phi: float
    cohesion: float
    friction_angle: float
    shear_modulus: float
    elastic_modulus: float = 2e8
    damping: float = 3e4
    max_stress_angle: tuple[float, float] = THETA_M
    slip_sinkage: float = 1.0
    rim_friction_angle: float | None = None
    preconsolidation: float = 0.0
    source: str = ""

    def __post_init__(self) -> None:
        where = f"soil {self.name!r}: "
        for field, low_open in (("n", True), ("k_c", False), ("k_phi", True),
                                ("cohesion", False), ("shear_modulus", True),
                                ("elastic_modulus", True), ("damping", False)):
            real(where + field, getattr(self, field), 0.0, 1e15, low_open=low_open)
        real(where + "friction_angle (degrees)", self.friction_angle, 0.0, 90.0,
             high_open=True)
        if not (isinstance(self.max_stress_angle, tuple) and len(self.max_stress_angle) == 2):
            raise TypeError(f"{where}max_stress_angle must be a tuple (c1, c2), got "
                            f"{self.max_stress_angle!r}")
        c1, c2 = (real(where + f"max_stress_angle c{k + 1}", c, 0.0, 1.0, low_open=False)
                  for k, c in enumerate(self.max_stress_angle))
        if c1 + c2 > 1.0:
            raise ValueError(f"{where}max_stress_angle c1 + c2 must be at most 1 (θ_m within "
                             f"the arc at full slip), got {c1} + {c2}")
        real(where + "slip_sinkage", self.slip_sinkage, 0.0, 1.9, low_open=False)
        if self.rim_friction_angle is not None:
            real(where + "rim_friction_angle (degrees)", self.rim_friction_angle, 0.0, 90.0,
                 high_open=True)
        real(where + "preconsolidation (Pa)", self.preconsolidation, 0.0, 1e9, low_open=False)

    def preconsolidation_depth(self, width: float) -> float:
        """d_c, m: the plastic depth the `preconsolidation` pressure pressed the soil to under a
        plate ``width`` m wide (Bekker's law inverted; 0 for a loose soil)."""
        if not self.preconsolidation:
            return 0.0
        return (self.preconsolidation / self.bekker_modulus(width)) ** (1.0 / self.n)

    def bekker_modulus(self, width: float) -> float:
        """k_c/b + k_φ for a wheel ``width`` m wide, N/m^(n+2)."""
        return self.k_c / width + self.k_phi

    @property
    def rim_friction(self) -> float:
        """tan δ: the friction coefficient of the shear at a smooth rim."""
        angle = self.friction_angle if self.rim_friction_angle is None else self.rim_friction_angle
        return math.tan(math.radians(angle))

    def to_dict(self) -> dict[str, object]:
        """The parameters by field name (JSON-ready: the tuple as a list)."""
        values = dataclasses.asdict(self)
        values["max_stress_angle"] = list(self.max_stress_angle)
        return values

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the parameters to ``path`` as JSON (read back by `Soil.load`)."""
        Path(path).write_text(json.dumps(self.to_dict(), indent=1) + "\n")

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Soil:
        """A soil from a JSON file of its parameters (`save`, or ``--fit``'s ``soil.json``).

        Raises:
            ValueError: not a JSON object, an unknown or missing field, or a value
                the soil refuses (the message names it).
        """
        try:
            values = json.loads(Path(path).read_text())
        except json.JSONDecodeError as error:
            raise ValueError(f"{path}: not JSON ({error})") from None
        if not isinstance(values, dict):
            raise ValueError(f"{path}: a soil is a JSON object of its parameters")
        fields = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(values) - fields)
        if unknown:
            raise ValueError(f"{path}: unknown soil fields {unknown}; valid: "
                             f"{', '.join(sorted(fields))}")
        if isinstance(values.get("max_stress_angle"), list):
            values["max_stress_angle"] = tuple(values["max_stress_angle"])
        try:
            return cls(**values)
        except TypeError as error:
            raise ValueError(f"{path}: {error}") from None


def bolton_friction_angle(critical_angle: float, relative_density: float) -> float:
    """A sand's peak friction angle at a relative density, degrees (Bolton 1986,
    Géotechnique 36(1):65–78, triaxial): φ = φ_cv + 3·I_R with the relative dilatancy
    index I_R = 5·D_R − 1 clipped to [0, 4] (his form below 150 kPa of mean stress, as
    under a rover's wheels).

    Args:
        critical_angle: φ_cv, the sand's critical-state friction angle, degrees.
        relative_density: D_R in [0, 1].
    """
    index = min(max(5.0 * real("relative density", relative_density, 0.0, 1.0,
                               low_open=False) - 1.0, 0.0), 4.0)
    return float(critical_angle) + 3.0 * index


#: The sand pool's two states (``docs/soil.md``, "The sand pool"): one sand, Wong's dry sand,
#: loose as published (D_R 0.2: its φ of 28° is the critical-state angle, I_R = 0), and
#: smoothed: levelled with a board pressed at `SMOOTHED_PRESSURE`, denser (D_R 0.5).
SLACK_DENSITY, SMOOTHED_DENSITY = 0.2, 0.5
#: The pressure the levelling board pressed the smoothed sand to, Pa (a 1 m × 0.1 m
#: board leaned on with 200 N: an assumption, the paper does not say how it smoothed).
SMOOTHED_PRESSURE = 2e3
_DRY_SAND = dict(n=1.1, k_c=0.99e3, k_phi=1528.43e3, cohesion=1.04e3, shear_modulus=0.01)

#: The soils of the reference data (``docs/soil.md``), each with its source and what in it
#: is an estimate.  Janosi K of the sands and GRC-1: 1 cm, the value of Chrono's SCM demos
#: for sand (LETE sand's and GRC-1's sources give none).  Two planetary regoliths:
#: Chrono's lunar set and NASA's GRC-1 simulant.
SOIL_PRESETS: dict[str, Soil] = {
    "dry_sand": Soil(
        "dry_sand", **_DRY_SAND, friction_angle=28.0,
        source="Wong, Theory of Ground Vehicles (2008), dry sand (Land Locomotion Lab); "
               "K = 1 cm as in Project Chrono's SCM vehicle demos (see docs/soil.md)"),
    "sand_slack": Soil(
        "sand_slack", **_DRY_SAND, friction_angle=bolton_friction_angle(28.0, SLACK_DENSITY),
        source="the sand pool's slack sand: Wong's dry sand as published (the dry_sand "
               "preset), read as loose (D_R 0.2, Bolton's I_R = 0: its 28° is φ_cv)"),
    "sand_smoothed": Soil(
        "sand_smoothed", **_DRY_SAND,
        friction_angle=bolton_friction_angle(28.0, SMOOTHED_DENSITY),
        preconsolidation=SMOOTHED_PRESSURE,
        source="the sand pool's smoothed sand: Wong's dry sand levelled with a board at "
               "2 kPa (an assumption: the compacted bed reloads on the multipass model's "
               "elastic line) and denser, D_R 0.5 (an assumption), φ 32.5° by Bolton 1986"),
    "lete_sand": Soil(
        "lete_sand", n=0.79, k_c=102e3, k_phi=5301e3, cohesion=1.3e3,
        friction_angle=31.1, shear_modulus=0.01,
        source="Wong, Theory of Ground Vehicles (2008), Table 2.3, LETE sand; K: the dry "
               "sand's (the table gives none)"),
    "ding2011_simulant": Soil(
        "ding2011_simulant", n=1.10, k_c=15.6e3, k_phi=2407.4e3, cohesion=0.25e3,
        friction_angle=31.9, shear_modulus=0.011,
        source="Ding et al. 2011, J. Terramechanics 48(1):27-45, Table 2 (the planetary "
               "soil simulant of their single-wheel tests)"),
    "lunar_regolith": Soil(
        "lunar_regolith", n=1.0, k_c=0.14e4, k_phi=0.82e6, cohesion=170.0,
        friction_angle=35.0, shear_modulus=0.0178, elastic_modulus=2e8, damping=3e4,
        source="Project Chrono's SCM rover demos (Viper, Curiosity): SetSoilParameters(Kphi "
               "0.82e6, Kc 0.14e4, n 1.0, c 170 Pa, phi 35 deg, Janosi 1.78e-2 m, elastic "
               "2e8 Pa/m, damping 3e4): a lunar-regolith set; all values the demo's"),
    "grc1": Soil(
        "grc1", n=0.8, k_c=0.7e3, k_phi=505e3, cohesion=250.0, friction_angle=38.0,
        shear_modulus=0.01,
        source="GRC-1, NASA Glenn's lunar terramechanics simulant (Oravec, Zeng & Asnani "
               "2010, J. Terramechanics 47(6):361-377), as a public rover-design toolkit's "
               "soil catalogue (RoverDevKit) reports it: n, k_c, k_phi, c, phi secondary, not "
               "checked against the original table; K = 1 cm is an estimate (the sands' "
               "value; the source gives none)"),
}


@dataclass
class WheelSoilForces:
    """The soil's action on each wheel, in the wheel's travel frame (arrays, one entry per wheel).

    Attributes:
        normal_force: N, along the surface normal (up).
        drawbar_pull: N, along the direction of travel (thrust minus resistance).
        resistive_torque: N·m, the torque the soil's shear exerts against the
            wheel's rotation (the driving torque a steady wheel needs).
        lateral_force: N, along the axle, against sideways sliding.
        peak_stress: Pa, the largest normal stress on the arc.
        contact_angle: rad, the entry angle at the soil surface the wheel meets.
    """

    normal_force: NDArray[np.float64]
    drawbar_pull: NDArray[np.float64]
    resistive_torque: NDArray[np.float64]
    lateral_force: NDArray[np.float64]
    peak_stress: NDArray[np.float64]
    contact_angle: NDArray[np.float64]


def _entry_angle(r: float, penetration: NDArray) -> NDArray[np.float64]:
    """Where the rim of a wheel ``penetration`` m into the soil meets its surface, rad (≤ 90°)."""
    return np.arccos(1.0 - np.minimum(penetration, r) / r)


def slip_sinkage_factor(slip: ArrayLike, coefficient: float = 1.0) -> NDArray[np.float64]:
    """Lyasko's ratio of total to compressive sinkage, (1 + a·|s|)/(1 − a·|s|/2), for |s| ≤ 1
    (a: `Soil.slip_sinkage`, 1 in Lyasko's theory)."""
    s = coefficient * np.minimum(np.abs(np.asarray(slip, dtype=np.float64)), 1.0)
    return (1.0 + s) / (1.0 - 0.5 * s)


_U = np.linspace(0.0, 1.0, N_ARC)
_W = np.full(N_ARC, 1.0 / (N_ARC - 1))
_W[[0, -1]] *= 0.5


def wheel_soil_forces(
    soil: Soil,
    radius: float,
    width: float,
    sinkage: ArrayLike,
    slip: ArrayLike,
    rut_depth: ArrayLike = 0.0,
    lateral_slip: ArrayLike = 0.0,
    motion: ArrayLike = 1.0,
    rolling: ArrayLike = 1.0,
    *,
    grouser_height: float = 0.0,
    grousers: int = 0,
) -> WheelSoilForces:
    """The Wong–Reece wheel–soil forces for wheels at given sinkages and slips.

    Args:
        soil: the soil.
        radius: wheel radius r, m.
        width: wheel width b, m.
        sinkage: depth of each wheel's lowest point below the undisturbed soil
            surface (a compacted bed's levelled surface, `Soil.preconsolidation`),
            m (≤ 0: not in contact; at most `MAX_SINKAGE` radii).
        slip: slip ratio s in [−1, 1] (positive: the rim runs faster than the
            wheel travels, driving; negative: skidding).
        rut_depth: plastic sinkage the soil ahead of the wheel already carries
            from earlier wheels, m (0: fresh soil).
        lateral_slip: tangent of the slip angle β, v_lateral / v_travel (-):
            the sideways shear, Janosi–Hanamoto on the arc's mean sideways
            displacement r·θ₁·tan β / 2 (after Ishigami et al. 2007).
        motion: 0 at rest … 1 moving (see `REST_SPEED`): scales the shear stress.
        rolling: 0 at rest … 1 travelling: scales the compaction resistance
            (the horizontal part of the normal stress, the work of pressing new
            soil ahead of the wheel).
        grouser_height, grousers: the wheel's grousers, m and a count (`Wheel`;
            0, 0: smooth).

    Returns:
        `WheelSoilForces`, each an array broadcast from the inputs.

    Raises:
        ValueError: a radius or width that is not positive, grousers `Wheel` refuses.
    """
    r = real("wheel radius (m)", radius, 0.0)
    b = real("wheel width (m)", width, 0.0)
    wheel = Wheel(r, b, grouser_height, grousers)
    arrays = np.broadcast_arrays(*(np.asarray(a, dtype=np.float64) for a in (
        sinkage, slip, rut_depth, lateral_slip, motion, rolling)))
    shape = arrays[0].shape
    z, s, d, lat, m, roll = (a.ravel() for a in arrays)
    z = np.minimum(np.maximum(z, 0.0), MAX_SINKAGE * r)
    s = np.minimum(np.maximum(s, -1.0), 1.0)
    d = np.minimum(np.maximum(d, 0.0), z)
    if soil.preconsolidation:  # the bed's compaction: a rut d_c deep under the whole surface
        preload = soil.preconsolidation_depth(b)
        z = np.where(z > 0.0, np.minimum(z + preload, MAX_SINKAGE * r), 0.0)
        d = np.minimum(d + preload, z)
    integrals = _arc_integrals(soil, r, b, z, s, d, wheel)
    theta_e = _entry_angle(r, z - d)
    forces = _assemble(soil, r, integrals, theta_e, lat, m, roll)
    return WheelSoilForces(*(np.reshape(f, shape) for f in (
        *forces, _peak_stress(soil, r, b, z, s, d), theta_e)))


def _arc_integrals(soil: Soil, r: float, b: float, z: NDArray, s: NDArray,
                   d: NDArray, wheel: Wheel | None = None) -> NDArray[np.float64]:
    """The stress integrals over the contact arc, (6, wheels), for 0 ≤ d ≤ z ≤ r, |s| ≤ 1.

    Rows: r·b∫σ cos θ, r·b∫τ sin θ, r·b∫σ sin θ, r·b∫τ cos θ, r²·b∫τ (the
    shear's torque) and r·b∫(c + σ tan φ) (the arc's shear strength), in N or N·m; with a
    grousered ``wheel``, the shear's rows on the cylinder through the grouser tips.
    """
    theta_e = _entry_angle(r, z - d)  # where the rim meets the soil it touches (a rut's floor)
    abs_s = np.abs(s)
    c1, c2 = soil.max_stress_angle
    theta_m = (c1 + c2 * abs_s) * theta_e
    theta = np.multiply.outer(theta_e, _U)  # (wheels, N_ARC): bottom (0) to entry
    # Wong–Reece: the rear region θ < θ_m carries the stress of the front angle
    # θ_e − θ·(θ_e − θ_m)/θ_m, which is the larger of the two angles there
    mirror = theta_e[:, None] - theta * ((theta_e - theta_m) / np.maximum(theta_m, 1e-12))[:, None]
    # the rim's depth below the undisturbed surface, m
    depth = np.maximum(z[:, None] - r * (1.0 - np.cos(np.maximum(theta, mirror))), 0.0)
    # Lyasko: only the compressive part of the sinkage loads the soil
    slipped = soil.slip_sinkage * abs_s
    compression = depth * ((1.0 - 0.5 * slipped) / (1.0 + slipped))[:, None]
    sigma = soil.bekker_modulus(b) * compression ** soil.n
    if d.any():  # reloading a rut: the stiff elastic line up to the plastic depth
        sigma = np.minimum(sigma, soil.elastic_modulus * np.maximum(depth - d[:, None], 0.0))
    sin = np.sin(theta)
    cos = np.cos(theta)
    if wheel is None or wheel.smooth:
        # no stress, no contact
        strength = (sigma > 0.0) * (soil.cohesion + sigma * soil.rim_friction)
        j = r * ((theta_e[:, None] - theta)
                 - (1.0 - s)[:, None] * (np.sin(theta_e)[:, None] - sin))
        tau = strength * np.sign(j) * -np.expm1(np.abs(j) * (-1.0 / soil.shear_modulus))
        integrands = np.stack([sigma * cos, tau * sin, sigma * sin, tau * cos, r * tau,
                               strength])
        return (integrands @ _W) * (r * b * theta_e)
    # grousers (`smac_gym.rover.wheel`): the shear on the cylinder through their tips, radius
    # r_s: a tip at angle θ has slid r_s·(θ₁ − θ) − r·(1 − s)·(sin θ₁ − sin θ) (the wheel
    # centre travels at r·ω·(1 − s)), on the area r_s·b·dθ, with the lever arm r_s; soil
    # on soil (φ) where a grouser is engaged, on the rim (δ) for the rest
    engaged = wheel.engaged(theta_e)[:, None]
    rs = wheel.radius + engaged * wheel.grouser_height
    friction = engaged * math.tan(math.radians(soil.friction_angle)) + (
        1.0 - engaged) * soil.rim_friction
    strength = (sigma > 0.0) * (soil.cohesion + sigma * friction)
    j = rs * (theta_e[:, None] - theta) - (r * (1.0 - s))[:, None] * (
        np.sin(theta_e)[:, None] - sin)
    tau = strength * np.sign(j) * -np.expm1(np.abs(j) * (-1.0 / soil.shear_modulus))
    area = rs / r
    integrands = np.stack([sigma * cos, area * tau * sin, sigma * sin, area * tau * cos,
                           area * rs * tau, area * strength])
    return (integrands @ _W) * (r * b * theta_e)


def _assemble(soil: Soil, r: float, integrals: NDArray, theta_e: NDArray, lat: NDArray,
              m: NDArray, roll: NDArray) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """Normal force, drawbar pull, resistive torque and lateral force from the integrals."""
    sigma_cos, tau_sin, sigma_sin, tau_cos, tau_moment, strength = integrals
    sideways = -np.expm1(np.abs(lat) * theta_e * (-0.5 * r / soil.shear_modulus))
    return (sigma_cos + m * tau_sin, m * tau_cos - roll * sigma_sin, m * tau_moment,
            -np.sign(lat) * m * strength * sideways)


def _peak_stress(soil: Soil, r: float, b: float, z: ArrayLike, s: ArrayLike,
                 d: ArrayLike) -> NDArray[np.float64]:
    """The normal stress at the angle of maximum stress θ_m, Pa."""
    z, s, d = (np.asarray(a, dtype=np.float64) for a in (z, s, d))
    theta_e = _entry_angle(r, z - d)
    c1, c2 = soil.max_stress_angle
    theta_m = (c1 + c2 * np.abs(s)) * theta_e
    depth = np.maximum(r * np.cos(theta_m) - (r - z), 0.0)
    bekker = soil.bekker_modulus(b) * (depth / slip_sinkage_factor(s, soil.slip_sinkage)
                                       ) ** soil.n
    return np.minimum(bekker, soil.elastic_modulus * np.maximum(depth - d, 0.0))


#: `SoilTable`'s grid: the sinkage below the soil the wheel touches (a rut's floor)
#: at r·(i/TABLE_Z)², slip in TABLE_S steps over [−1, 1], the rut's depth at
#: r·(k/TABLE_RUT)² (fine where forces change fastest).
TABLE_Z, TABLE_S, TABLE_RUT = 64, 40, 20


class SoilTable:
    """`wheel_soil_forces` tabulated for one soil and wheel: the simulator's inner loop.

    The arc integrals of `_arc_integrals` on a grid of the sinkage into the
    soil the wheel touches (z − d), slip and rut depth d, interpolated
    trilinearly, one wheel at a time with Python floats (for
    a handful of wheels per physics step this is an order of magnitude faster
    than the quadrature).  `tests/rover/test_soil.py` bounds its difference from
    the quadrature.

    Args:
        soil: the soil.
        radius, width: the wheel's, m.
        grouser_height, grousers: its grousers, m and a count (`Wheel`; 0, 0: smooth).

    Raises:
        ValueError: a radius or width that is not positive, grousers `Wheel` refuses.
    """

    def __init__(self, soil: Soil, radius: float, width: float, *,
                 grouser_height: float = 0.0, grousers: int = 0) -> None:
        self.soil = soil
        self.radius = real("wheel radius (m)", radius, 0.0)
        self.width = real("wheel width (m)", width, 0.0)
        self.wheel = Wheel(self.radius, self.width, grouser_height, grousers)
        r = self.radius
        deepest = MAX_SINKAGE * r
        p = deepest * (np.arange(TABLE_Z + 1) / TABLE_Z) ** 2
        s = np.linspace(-1.0, 1.0, TABLE_S + 1)
        d = deepest * (np.arange(TABLE_RUT + 1) / TABLE_RUT) ** 2
        pp, ss, dd = (a.ravel() for a in np.meshgrid(p, s, d, indexing="ij"))
        zz = np.minimum(pp + dd, deepest)
        integrals = _arc_integrals(soil, r, self.width, zz, ss, zz - pp, self.wheel)
        #: the six integrals at each grid node (ip, js, kd), flat: (ip·(S+1) + js)·(RUT+1) + kd
        self._nodes: list[tuple[float, ...]] = [tuple(row) for row in integrals.T.tolist()]
        self._strides = ((TABLE_S + 1) * (TABLE_RUT + 1), TABLE_RUT + 1)
        self._k = soil.bekker_modulus(self.width)
        self._preload = soil.preconsolidation_depth(self.width)
        self._sideways = -0.5 * r / soil.shear_modulus
        #: the memory the table holds, bytes (its nodes: a list of tuples of six floats)
        self.nbytes = sys.getsizeof(self._nodes) + len(self._nodes) * (
            sys.getsizeof(self._nodes[0]) + 6 * sys.getsizeof(1.0))

    def integrals(self, z: float, s: float, d: float) -> list[float]:
        """The six arc integrals at sinkage ``z`` (m), slip ``s`` and rut depth ``d`` (m).

        For 0 ≤ d ≤ z ≤ r and |s| ≤ 1 (`forces` clamps them).
        """
        deepest = MAX_SINKAGE * self.radius
        u = math.sqrt((z - d) / deepest) * TABLE_Z
        v = (s + 1.0) * (0.5 * TABLE_S)
        w = math.sqrt(d / deepest) * TABLE_RUT
        i, j, k = int(u), int(v), int(w)
        i = i if i < TABLE_Z else TABLE_Z - 1
        j = j if j < TABLE_S else TABLE_S - 1
        k = k if k < TABLE_RUT else TABLE_RUT - 1
        fu, fv, fw = u - i, v - j, w - k
        dz, ds = self._strides
        n = self._nodes
        base = i * dz + j * ds + k
        # trilinear: the eight corners of the cell, weighted
        a, b = (1 - fu) * (1 - fv), (1 - fu) * fv
        c, e = fu * (1 - fv), fu * fv
        weights = (a * (1 - fw), a * fw, b * (1 - fw), b * fw,
                   c * (1 - fw), c * fw, e * (1 - fw), e * fw)
        corners = (n[base], n[base + 1], n[base + ds], n[base + ds + 1], n[base + dz],
                   n[base + dz + 1], n[base + dz + ds], n[base + dz + ds + 1])
        w0, w1, w2, w3, w4, w5, w6, w7 = weights
        return [w0 * p0 + w1 * p1 + w2 * p2 + w3 * p3 + w4 * p4 + w5 * p5 + w6 * p6 + w7 * p7
                for p0, p1, p2, p3, p4, p5, p6, p7 in zip(*corners, strict=True)]

    def forces(self, z: float, s: float, d: float, lat: float, m: float,
               roll: float) -> tuple[float, float, float, float, float, float]:
        """Normal force, pull, torque, lateral force (N, N·m), peak stress (Pa), entry angle (rad).

        The arguments as `wheel_soil_forces`', for one wheel, as floats.
        """
        r = self.radius
        if z <= 0.0:
            return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
        if self._preload:  # a compacted bed (`Soil.preconsolidation`)
            z, d = z + self._preload, d + self._preload
        z = z if z < MAX_SINKAGE * r else MAX_SINKAGE * r
        d = 0.0 if d < 0.0 else (d if d < z else z)
        s = -1.0 if s < -1.0 else (s if s < 1.0 else 1.0)
        sigma_cos, tau_sin, sigma_sin, tau_cos, tau_moment, strength = self.integrals(z, s, d)
        theta_e = math.acos(1.0 - (z - d) / r) if z - d < r else 0.5 * math.pi
        sideways = -math.expm1(abs(lat) * theta_e * self._sideways)
        abs_s = abs(s)
        c1, c2 = self.soil.max_stress_angle
        theta_m = (c1 + c2 * abs_s) * theta_e
        depth = max(r * math.cos(theta_m) - (r - z), 0.0)
        slipped = self.soil.slip_sinkage * abs_s
        peak = min(self._k * (depth * (1.0 - 0.5 * slipped) / (1.0 + slipped)) ** self.soil.n,
                   self.soil.elastic_modulus * max(depth - d, 0.0))
        return (sigma_cos + m * tau_sin, m * tau_cos - roll * sigma_sin, m * tau_moment,
                -math.copysign(m * strength * sideways, lat) if lat else 0.0, peak, theta_e)


#: The most memory the tables `soil_table` keeps may take, bytes (about four tables; the least
#: recently used goes first, and the newest is always kept).
TABLE_CACHE_BYTES = 64 * 2**20
_tables: OrderedDict[tuple[Soil, float, float, float, int], SoilTable] = OrderedDict()


def soil_table(soil: Soil, radius: float, width: float, *, grouser_height: float = 0.0,
               grousers: int = 0) -> SoilTable:
    """The `SoilTable` of a soil and wheel, built once while it stays among the recently used
    (a pure function of its arguments; `TABLE_CACHE_BYTES` bounds what is kept)."""
    key = (soil, radius, width, grouser_height, grousers)
    table = _tables.get(key)
    if table is None:
        table = _tables[key] = SoilTable(soil, radius, width, grouser_height=grouser_height,
                                         grousers=grousers)
        while len(_tables) > 1 and sum(t.nbytes for t in _tables.values()) > TABLE_CACHE_BYTES:
            _tables.popitem(last=False)
    _tables.move_to_end(key)
    return table


def equilibrium(
    soil: Soil, radius: float, width: float, load: float, slip: ArrayLike,
    rut_depth: float = 0.0, *, grouser_height: float = 0.0, grousers: int = 0,
) -> tuple[NDArray[np.float64], WheelSoilForces]:
    """The sinkage at which the soil carries ``load`` N, at each slip, and the forces there.

    The root of `wheel_soil_forces`' normal force (which grows with sinkage) less
    the load between no sinkage and one radius, by the Illinois variant of
    regula falsi (it keeps the root bracketed and converges in about ten
    evaluations, where bisection takes fifty); a load the soil cannot carry
    within one radius gives one radius.  ``grouser_height`` and ``grousers``
    as there.

    Returns:
        ``(sinkage m, forces)``, arrays over ``slip``.

    Raises:
        ValueError: a radius or width that is not positive, a negative load, grousers
            `Wheel` refuses.
    """
    lugs: dict[str, Any] = {"grouser_height": grouser_height, "grousers": grousers}
    radius = real("wheel radius (m)", radius, 0.0)
    real("load (N)", load, 0.0, low_open=False)
    s = np.atleast_1d(np.asarray(slip, dtype=np.float64))

    def excess(z: NDArray) -> NDArray:
        return wheel_soil_forces(soil, radius, width, z, s, rut_depth, **lugs).normal_force - load

    low, high = np.zeros_like(s), np.full_like(s, radius)
    f_low, f_high = np.full_like(s, -load), excess(high)
    z = np.where(f_high <= 0.0, high, low)
    open_ = f_high > 0.0 if load > 0.0 else np.zeros_like(s, dtype=bool)
    side = np.zeros_like(s)  # which end the last step moved: −1 low, +1 high
    tolerance = 1e-10 * max(load, 1.0)
    for _ in range(100):
        if not open_.any():
            break
        span = f_high - f_low
        secant = high - f_high * (high - low) / np.where(span > 0.0, span, 1.0)
        c = np.where(open_, np.clip(secant, low, high), z)
        f_c = excess(c)
        above = f_c > 0.0
        # Illinois: an end kept twice in a row has its value halved, so the other moves
        f_low = np.where(open_ & above & (side > 0), 0.5 * f_low, f_low)
        f_high = np.where(open_ & ~above & (side < 0), 0.5 * f_high, f_high)
        high, f_high = np.where(open_ & above, c, high), np.where(open_ & above, f_c, f_high)
        low, f_low = np.where(open_ & ~above, c, low), np.where(open_ & ~above, f_c, f_low)
        side = np.where(above, 1.0, -1.0)
        z = np.where(open_, c, z)
        open_ &= (np.abs(f_c) > tolerance) & (high - low > 1e-15 * radius)
    return z, wheel_soil_forces(soil, radius, width, z, s, rut_depth, **lugs)
