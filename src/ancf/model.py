"""What the user describes: members, sections, materials, supports, joints and loads of a planar structure."""

import math
from dataclasses import dataclass, field, replace

import numpy as np

from ancf import geometry
from ancf.elements import MEMBER_KINDS, element_type
from ancf.errors import ModelError
from ancf.time_functions import TimeFunction, finite_number

JOINT_METHODS = ("transformation", "constraint", "hinge")
SUPPORT_KINDS = ("pinned", "clamped", "roller")
DRIVE_SUPPORT_KINDS = ("pinned", "clamped")  # a drive is a moving support of these kinds


def _positive(value, what: str) -> float:
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise ModelError(f"{what} must be a number, got {value!r}") from None
    if not math.isfinite(value) or value <= 0.0:
        raise ModelError(f"{what} must be positive and finite, got {value!r}")
    return value


def _vector(value, what: str, dimension: int = 2) -> tuple[float, ...]:
    """value as a tuple of `dimension` finite numbers, or a ModelError naming `what`."""
    shape = "a pair of numbers (x, y)" if dimension == 2 else "three numbers (x, y, z)"
    try:
        numbers = tuple(float(v) for v in value)
    except (TypeError, ValueError):
        raise ModelError(f"{what} must be {shape}, got {value!r}") from None
    if len(numbers) != dimension:
        raise ModelError(f"{what} must be {shape} (the structure has dimension {dimension}), got {value!r}")
    if not all(math.isfinite(v) for v in numbers):
        raise ModelError(f"{what} must be finite, got {value!r}")
    return numbers


def _amplitude(amplitude, where: str) -> TimeFunction | None:
    if amplitude is not None and not isinstance(amplitude, TimeFunction):
        raise ModelError(f"{where}: an amplitude must be a TimeFunction (or None), got {amplitude!r}")
    return amplitude


def check_name(name: str) -> str:
    """A name of a member, section or material: 1 to 100 printable characters, without '/' or '\\',
    and not '.' or '..', since a member's name is an HDF5 group of the results and appears in files."""
    if (
        not name.strip()
        or len(name) > 100
        or not name.isprintable()
        or name in (".", "..")
        or any(c in name for c in "/\\")
    ):
        raise ModelError(
            "a name must be 1 to 100 printable characters without '/' or '\\', and not '.' or '..' "
            f"(it names an HDF5 group), got {name!r}"
        )
    return name


@dataclass(frozen=True)
class Material:
    """Linear elastic material: Young's modulus E [Pa], density [kg/m^3] and Poisson's ratio (for
    the shear modulus G = E / (2 (1 + poisson)) of members in space)."""

    E: float
    density: float
    poisson: float = 0.3

    def __post_init__(self):
        object.__setattr__(self, "E", _positive(self.E, "Young's modulus E"))
        object.__setattr__(self, "density", _positive(self.density, "density"))
        poisson = finite_number(self.poisson, "Poisson's ratio")
        if not -1.0 < poisson < 0.5:
            raise ModelError(f"Poisson's ratio must lie in (-1, 0.5), got {poisson!r}")
        object.__setattr__(self, "poisson", poisson)

    @property
    def G(self) -> float:
        """The shear modulus [Pa]."""
        return self.E / (2.0 * (1.0 + self.poisson))


@dataclass(frozen=True)
class Section:
    """Cross-section [SI units] with its axes y (along its `height`; in the plane the member's left
    normal) and z (along its `width`; out of the plane).

    A: area; I: second moment about z, for bending in the member's plane (the planar I, and the one
    bending stiffness of a cable); I_y: about y (0: none given); J: torsion constant (0: none given);
    shear_y, shear_z: shear correction factors (shear areas shear_y A, shear_z A).
    """

    A: float
    I: float = 0.0  # noqa: E741 - the standard symbol
    I_y: float = 0.0
    J: float = 0.0
    shear_y: float = 5.0 / 6.0
    shear_z: float = 5.0 / 6.0

    def __post_init__(self):
        object.__setattr__(self, "A", _positive(self.A, "section area A"))
        for name, what in (("I", "section inertia I"), ("I_y", "section inertia I_y"), ("J", "torsion constant J")):
            if getattr(self, name) != 0.0:
                object.__setattr__(self, name, _positive(getattr(self, name), what))
        for name in ("shear_y", "shear_z"):
            object.__setattr__(self, name, _positive(getattr(self, name), f"shear factor {name}"))

    @property
    def I_polar(self) -> float:
        """I + I_y, the polar moment about the centroid (the rotary inertia of torsion per density)."""
        return self.I + self.I_y

    @classmethod
    def rectangle(cls, width: float, height: float) -> "Section":
        """Rectangular section b x H (width along z, height along y): A = bH, I = bH^3/12, I_y = Hb^3/12,
        J from St. Venant's series (rectangle_torsion), shear factors 5/6."""
        b = _positive(width, "section width")
        h = _positive(height, "section height")
        A = _positive(b * h, "section area A = width x height")  # 0 or inf where the product under- or overflows
        I = _positive(b * h * h * h / 12.0, "section inertia I = width x height^3 / 12")  # noqa: E741
        # I_y and J stay unchecked here (0 where they underflow): a member checks what its element reads
        return cls(A, I, h * b * b * b / 12.0, rectangle_torsion(b, h))

    @classmethod
    def circle(cls, diameter: float) -> "Section":
        """Solid circular section: A = pi d^2 / 4, I = I_y = pi d^4 / 64, J = pi d^4 / 32, shear factors 0.9."""
        d = _positive(diameter, "section diameter")
        A = _positive(math.pi * d * d / 4.0, "section area A = pi d^2 / 4")
        I = _positive(math.pi * d**4 / 64.0, "section inertia I = pi d^4 / 64")  # noqa: E741
        return cls(A, I, I, 2.0 * I, 0.9, 0.9)


def rectangle_torsion(width: float, height: float, terms: int = 50) -> float:
    """St. Venant's torsion constant of a solid rectangle: J = beta a b^3 with a >= b its sides and
    beta = (1 - 192 b / (pi^5 a) sum_(n odd) tanh(n pi a / (2 b)) / n^5) / 3 (Timoshenko & Goodier,
    Theory of Elasticity, 3rd ed., 1970, section 109); the series' terms fall like 1/n^5."""
    a, b = max(width, height), min(width, height)
    n = np.arange(1, 2 * terms, 2, dtype=float)
    series = float(np.sum(np.tanh(n * math.pi * a / (2.0 * b)) / n**5))
    return (1.0 - 192.0 * b / (math.pi**5 * a) * series) * a * b**3 / 3.0


@dataclass(frozen=True)
class Member:
    """A straight member from `start` to `end`, meshed into `elements` equal elements of its kind:
    "beam" (the ANCF cable element: axial force and bending) or "bar" (axial force only; consistent
    mass unless lumped_mass)."""

    name: str
    start: tuple[float, ...]
    end: tuple[float, ...]
    section: Section
    material: Material
    elements: int
    kind: str = "beam"
    lumped_mass: bool = False
    section_y: tuple[float, ...] | None = None  # a frame's: the direction its section's y axis leans to

    @property
    def length(self) -> float:
        return math.dist(self.start, self.end)

    @property
    def direction(self) -> np.ndarray:
        """Unit vector from start to end."""
        return (np.array(self.end) - np.array(self.start)) / self.length

    @property
    def dimension(self) -> int:
        return len(self.start)

    @property
    def EA(self) -> float:
        return self.material.E * self.section.A

    @property
    def EI(self) -> float:
        """E I: bending in the member's plane (about the section's z axis)."""
        return self.material.E * self.section.I

    @property
    def EI_y(self) -> float:
        """E I_y: bending about the section's y axis."""
        return self.material.E * self.section.I_y

    @property
    def GJ(self) -> float:
        return self.material.G * self.section.J

    @property
    def GA_y(self) -> float:
        return self.material.G * self.section.shear_y * self.section.A

    @property
    def GA_z(self) -> float:
        return self.material.G * self.section.shear_z * self.section.A

    @property
    def rho_A(self) -> float:
        return self.material.density * self.section.A

    @property
    def rho_I(self) -> float:
        """density I: the rotary inertia per length of the section turning about its z axis."""
        return self.material.density * self.section.I

    @property
    def rho_I_y(self) -> float:
        return self.material.density * self.section.I_y

    @property
    def element_type(self):
        return element_type(self.kind, self.dimension)


# the section value each member property needs, where a section may leave it out (0: none given)
SECTION_NEEDS = {"EI": ("I", "second moment of area I"), "EI_y": ("I_y", "second moment of area I_y")}
SECTION_NEEDS |= {"GJ": ("J", "torsion constant J"), "rho_I": ("I", "second moment of area I")}
SECTION_NEEDS |= {"rho_I_y": ("I_y", "second moment of area I_y")}


@dataclass(frozen=True)
class Support:
    """`pinned`: position fixed; `clamped`: position and slope direction fixed; `roller`: the position
    held along `normal` only (free to slide normal to it: along a line in the plane, a plane in space)."""

    point: tuple[float, ...]
    kind: str
    normal: tuple[float, ...] | None = None  # a roller's: the one direction it holds, a unit vector


@dataclass(frozen=True)
class Joint:
    """The joint at `point`: rigid by `method` "transformation" or "constraint", or a "hinge"
    (positions shared, slopes free); `members` optionally names the members it joins."""

    point: tuple[float, ...]
    method: str
    members: tuple[str, ...] | None = None


@dataclass(frozen=True)
class PointLoad:
    """Force (fx, fy) [N] at a node of the mesh, times its amplitude (None: constant)."""

    point: tuple[float, ...]
    force: tuple[float, ...]
    amplitude: TimeFunction | None = None


@dataclass(frozen=True)
class DistributedLoad:
    """Force per undeformed length (fx, fy) [N/m] along a whole member, fixed in direction, times its amplitude."""

    member: str
    force_per_length: tuple[float, ...]
    amplitude: TimeFunction | None = None


@dataclass(frozen=True)
class MomentLoad:
    """A concentrated moment [N m] at a node of a beam (in the plane counterclockwise positive, in
    space a vector), times its amplitude; `member` names the beam it acts on where members meet in a hinge."""

    point: tuple[float, ...]
    moment: float | tuple[float, ...]  # in space a vector
    amplitude: TimeFunction | None = None
    member: str | None = None


@dataclass(frozen=True)
class Drive:
    """Prescribed motion at a member end: a support whose position is (x0 + x(t), y0 + y(t)) (and
    z0 + z(t) in space) and, if `kind` is "clamped", whose slope's angle is theta0 + angle(t) (in
    space: whose slope's direction is the reference one turned by angle(t) about `axis`); x0, y0,
    z0, theta0 are the reference, a function None holds its value."""

    point: tuple[float, ...]
    kind: str = "clamped"
    x: TimeFunction | None = None
    y: TimeFunction | None = None
    angle: TimeFunction | None = None
    z: TimeFunction | None = None
    axis: tuple[float, ...] | None = None  # in space: the axis the slope turns about (unit)


@dataclass
class Structure:
    """A frame of straight members joined rigidly where their ends meet, in the plane (dimension 2,
    points (x, y)) or in space (dimension 3, points (x, y, z)).

    Every point where two or more member ends meet is a joint; its method is `joint_method`
    unless an `add_joint()` call sets it for that point. Bars join by their position only.
    """

    joint_method: str = "transformation"
    dimension: int = 2
    members: list[Member] = field(default_factory=list)
    supports: list[Support] = field(default_factory=list)
    joints: list[Joint] = field(default_factory=list)
    point_loads: list[PointLoad] = field(default_factory=list)
    distributed_loads: list[DistributedLoad] = field(default_factory=list)
    moments: list[MomentLoad] = field(default_factory=list)
    drives: list[Drive] = field(default_factory=list)
    gravity: tuple[float, ...] | None = None  # None: no gravity
    gravity_amplitude: TimeFunction | None = None

    def __post_init__(self):
        if self.joint_method not in JOINT_METHODS:
            raise ModelError(f"joint method must be one of {JOINT_METHODS}, got {self.joint_method!r}")
        if self.dimension not in (2, 3) or isinstance(self.dimension, bool):
            raise ModelError(f"a structure's dimension is 2 (planar) or 3 (in space), got {self.dimension!r}")
        if self.gravity is None:
            self.gravity = (0.0,) * self.dimension

    def add_member(
        self,
        name,
        start,
        end,
        section: Section | None = None,
        material: Material | None = None,
        elements: int = 1,
        *,
        width: float | None = None,
        height: float | None = None,
        E: float | None = None,
        density: float | None = None,
        kind: str = "beam",
        lumped_mass: bool = False,
        section_y=None,
    ) -> Member:
        """Add a straight member of `kind` "beam", "bar" or (in space) "frame"; the section may be
        given as width x height, the material as E, density. A frame's `section_y` is a vector whose
        part normal to the member is its section's y axis (the axis of `height` and of the bending
        stiffness EI; default: global z x the member's axis, global x x it along z)."""
        name = str(name)
        where = f"member {name!r}"
        try:
            check_name(name)
        except ModelError as err:
            raise ModelError(f"{where}: {err}") from None
        if name in self._names():
            raise ModelError(f"{where}: a member of that name already exists")
        try:
            if section is None:
                if width is None or height is None:
                    raise ModelError("give a section, or its width and height")
                section = Section.rectangle(width, height)
            if material is None:
                if E is None or density is None:
                    raise ModelError("give a material, or E and density")
                material = Material(E, density)
            start = _vector(start, "start point", self.dimension)
            end = _vector(end, "end point", self.dimension)
        except ModelError as err:
            raise ModelError(f"{where}: {err}") from None
        if not isinstance(section, Section) or not isinstance(material, Material):
            raise ModelError(f"{where}: section must be a Section and material a Material")
        if isinstance(elements, bool) or not isinstance(elements, (int, np.integer)) or elements < 1:
            raise ModelError(f"{where}: number of elements must be a positive integer, got {elements!r}")
        if kind not in MEMBER_KINDS:
            raise ModelError(f"{where}: kind must be one of {MEMBER_KINDS}, got {kind!r}")
        try:
            properties = element_type(kind, self.dimension).properties
        except ModelError as err:
            raise ModelError(f"{where}: {err}") from None
        for value, what in (SECTION_NEEDS[p] for p in properties if p in SECTION_NEEDS):
            if getattr(section, value) == 0.0:
                raise ModelError(f"{where}: a {kind} needs the section's {what}")
        if lumped_mass and kind != "bar":
            raise ModelError(f"{where}: lumped mass is offered for bars only")
        if section_y is not None:
            if kind != "frame":
                raise ModelError(f"{where}: section_y orients a frame's section; a {kind} has no section orientation")
            section_y = _vector(section_y, "section_y", self.dimension)
            if not any(section_y):
                raise ModelError(f"{where}: section_y must not be zero")
        member = Member(name, start, end, section, material, int(elements), kind, bool(lumped_mass), section_y)
        if section_y is not None:
            try:
                geometry.member_frame(np.array(member.direction), section_y)
            except ValueError as err:
                raise ModelError(f"{where}: {err}") from None
        if member.length <= 1e-12 * max(1.0, *map(abs, start + end)):
            raise ModelError(f"{where}: zero length (start and end are both {start})")
        if not math.isfinite(member.length):
            raise ModelError(f"{where}: its length from {start} to {end} overflows")
        products = {"E A": member.EA, "density A": member.rho_A} | ({"E I": member.EI} if section.I else {})
        products |= ({"E I_y": member.EI_y} if section.I_y else {}) | ({"G J": member.GJ} if section.J else {})
        for what, value in products.items():
            if not 0.0 < value < math.inf:
                raise ModelError(f"{where}: {what} = {value!r} is beyond floating point (0 or overflowing)")
        names = self._names()
        names[name] = len(self.members)
        self.members.append(member)
        self.__dict__["_name_index"] = ((id(self.members), len(self.members)), names)
        return member

    def add_support(self, point, kind: str, normal=None) -> Support:
        """Support the structure at a member end or node: 'pinned', 'clamped', or 'roller', which
        holds the position along `normal` only (a vector, required for a roller)."""
        point = _vector(point, "support point", self.dimension)
        if kind not in SUPPORT_KINDS:
            raise ModelError(f"support at {point}: kind must be one of {SUPPORT_KINDS}, got {kind!r}")
        if (normal is None) == (kind == "roller"):
            raise ModelError(f"support at {point}: a roller needs its normal, and only a roller has one")
        if normal is not None:
            normal = _vector(normal, "roller normal", self.dimension)
            size = math.hypot(*normal)
            if not 0.0 < size < math.inf:
                raise ModelError(f"support at {point}: the roller's normal {normal} has no direction")
            normal = tuple(x / size for x in normal)
        support = Support(point, kind, normal)
        self.supports.append(support)
        return support

    def add_joint(self, point, method: str, members=None) -> Joint:
        """Set the slope-discontinuity method of the joint at `point` (optionally naming its members)."""
        point = _vector(point, "joint point", self.dimension)
        if method not in JOINT_METHODS:
            raise ModelError(f"joint at {point}: method must be one of {JOINT_METHODS}, got {method!r}")
        joint = Joint(point, method, None if members is None else tuple(str(m) for m in members))
        self.joints.append(joint)
        return joint

    def add_point_load(self, point, force, amplitude: TimeFunction | None = None) -> PointLoad:
        """A force (fx, fy) at a mesh node, times amplitude(t) (None: constant)."""
        where = "point load"
        load = PointLoad(
            _vector(point, f"{where} position", self.dimension),
            _vector(force, f"{where} force", self.dimension),
            _amplitude(amplitude, where),
        )
        self.point_loads.append(load)
        return load

    def add_distributed_load(self, member: str, force_per_length, amplitude: TimeFunction | None = None):
        """A force per length (fx, fy) along a whole member, times amplitude(t) (None: constant)."""
        where = f"distributed load on {member!r}"
        load = DistributedLoad(
            str(member), _vector(force_per_length, where, self.dimension), _amplitude(amplitude, where)
        )
        self.distributed_loads.append(load)
        return load

    def add_moment(self, point, moment, amplitude: TimeFunction | None = None, member=None) -> MomentLoad:
        """A concentrated moment [N m] at a beam node, times amplitude(t): in the plane a number
        (counterclockwise positive), in space a vector (mx, my, mz)."""
        point = _vector(point, "moment position", self.dimension)
        where = f"moment at {point}"
        if self.dimension == 2:
            value = finite_number(moment, f"{where}: the moment")
        else:
            value = _vector(moment, f"{where}: the moment", self.dimension)
        load = MomentLoad(point, value, _amplitude(amplitude, where), None if member is None else str(member))
        self.moments.append(load)
        return load

    def add_drive(self, point, kind: str = "clamped", *, x=None, y=None, angle=None, z=None, axis=None) -> Drive:
        """A driven support at a member end: position x0 + x(t), y0 + y(t) (+ z0 + z(t) in space)
        [m] and, clamped, slope angle theta0 + angle(t) [rad] (in space: the slope's direction
        turned by angle(t) about `axis`, a vector); TimeFunctions, None holds the value."""
        point = _vector(point, "drive position", self.dimension)
        where = f"drive at {point}"
        if kind not in DRIVE_SUPPORT_KINDS:
            raise ModelError(f"{where}: kind must be one of {DRIVE_SUPPORT_KINDS}, got {kind!r}")
        if angle is not None and kind != "clamped":
            raise ModelError(f"{where}: a pinned drive leaves the slope free: an angle needs kind = 'clamped'")
        if self.dimension == 2 and (z is not None or axis is not None):
            raise ModelError(f"{where}: z and axis are for structures in space (dimension 3)")
        if self.dimension == 3:
            if angle is not None and axis is None:
                raise ModelError(f"{where}: in space an angle turns the slope about an axis: give an axis (ax, ay, az)")
            if axis is not None and angle is None:
                raise ModelError(f"{where}: an axis without an angle turns nothing: give an angle or no axis")
            if axis is not None:
                axis = _vector(axis, f"{where}: axis", 3)
                norm = math.hypot(*axis)  # without overflow or underflow of the squares
                if not norm > 0:
                    raise ModelError(f"{where}: axis must not be zero")
                axis = tuple(a / norm for a in axis)
        motions = (("x", x), ("y", y), ("z", z), ("angle", angle))
        functions = {name: _amplitude(f, f"{where}: {name}") for name, f in motions}
        for name, f in functions.items():
            if f is not None and not f.continuous:
                raise ModelError(f"{where}: {name} is a step, a jump that no support can follow: use a ramp or a table")
        drive = Drive(point, kind, axis=axis, **functions)
        self.drives.append(drive)
        return drive

    def set_gravity(self, acceleration, amplitude: TimeFunction | None = None) -> None:
        """Gravitational acceleration vector (gx, gy) [m/s^2], e.g. (0, -9.81), times amplitude(t)."""
        self.gravity = _vector(acceleration, "gravity", self.dimension)
        self.gravity_amplitude = _amplitude(amplitude, "gravity")

    def in_space(self, rotation=None, origin=None) -> "Structure":
        """This planar structure in space: every point (x, y) at origin + rotation @ (x, y, 0), every
        force and gravity turned alike (default: in the x-y plane, as it is); a moment M becomes the
        vector M rotation @ e_z, a drive's angle a turn about rotation @ e_z (a drive that moves its
        point, x(t) or y(t), is refused: its motion is along the plane's axes)."""
        if self.dimension != 2:
            raise ModelError("in_space: the structure is in space already")
        if any(d.x is not None or d.y is not None for d in self.drives):
            raise ModelError("in_space: a drive that moves its point (x or y) is not carried into space")
        R = np.eye(3) if rotation is None else np.asarray(rotation, dtype=float)
        o = np.zeros(3) if origin is None else np.asarray(origin, dtype=float)

        def point(p):
            return tuple(float(x) for x in o + R @ np.array([p[0], p[1], 0.0]))

        def vector(v):
            return tuple(float(x) for x in R @ np.array([v[0], v[1], 0.0]))

        return replace(
            self,
            dimension=3,
            members=[replace(m, start=point(m.start), end=point(m.end)) for m in self.members],
            supports=[replace(x, point=point(x.point)) for x in self.supports],
            joints=[replace(x, point=point(x.point)) for x in self.joints],
            point_loads=[replace(x, point=point(x.point), force=vector(x.force)) for x in self.point_loads],
            distributed_loads=[replace(x, force_per_length=vector(x.force_per_length)) for x in self.distributed_loads],
            moments=[replace(x, point=point(x.point), moment=tuple(x.moment * R[:, 2])) for x in self.moments],
            drives=[replace(x, point=point(x.point), axis=tuple(R[:, 2])) for x in self.drives],
            gravity=vector(self.gravity),
        )

    def _names(self) -> dict[str, int]:
        """Index of every member by name, rebuilt when `members` was changed from outside."""
        key, index = self.__dict__.get("_name_index", (None, None))
        if key != (id(self.members), len(self.members)):
            index = {m.name: i for i, m in enumerate(self.members)}
            self.__dict__["_name_index"] = ((id(self.members), len(self.members)), index)
        return index

    def member(self, name: str) -> Member:
        """The member called `name`."""
        i = self._names().get(name)
        if i is None or self.members[i].name != name:
            raise ModelError(f"no member called {name!r}; members are {[m.name for m in self.members]}")
        return self.members[i]
