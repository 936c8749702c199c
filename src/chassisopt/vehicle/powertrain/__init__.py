"""Engine (powertrain) suspension: a 6-DOF rigid powertrain on mounts and torque rods.

Modules: :mod:`.parameters` (powertrain, layouts, vehicle, file loading),
:mod:`.assembly` (mount stiffness matrix), :mod:`.statics` (steady manoeuvres),
:mod:`.modes` (modes, kinetic-energy decoupling, torque-roll axis),
:mod:`.transmissibility` (uneven road), :mod:`.noise` (2nd-order run-up SPL),
:mod:`.model` (the three built-in models). Physics: docs/physics.md §4.
"""

from .assembly import local_stiffness, mount_transforms, skew, stiffness_matrix
from .model import EngineSuspension, EngineThreeMounts, EngineThreeMountsRod, EngineTwoMountsRod
from .modes import COORDINATES, RigidBodyModes, mode_table, rigid_body_modes, torque_roll_axis
from .noise import AcousticTransfer, RunUpResponse, load_acoustic_transfer, run_up_response, second_order_excitation
from .parameters import (
    LAYOUT_NAMES,
    EngineSuspensionParameters,
    Layout,
    LinearVehicle,
    Mount,
    Powertrain,
    euler_rotation,
    load_layout,
    load_powertrain,
    load_vehicle,
    reference_layout,
)
from .statics import STEADY_MANOEUVRES, mount_deflections, static_response, steady_loads
from .transmissibility import feet_transmissibility

__all__ = [
    "AcousticTransfer", "COORDINATES", "EngineSuspension", "EngineSuspensionParameters", "EngineThreeMounts",
    "EngineThreeMountsRod", "EngineTwoMountsRod", "LAYOUT_NAMES", "Layout", "LinearVehicle", "Mount", "Powertrain",
    "RigidBodyModes", "RunUpResponse", "STEADY_MANOEUVRES", "euler_rotation", "feet_transmissibility",
    "load_acoustic_transfer", "load_layout", "load_powertrain", "load_vehicle", "local_stiffness", "mode_table",
    "mount_deflections", "mount_transforms", "reference_layout", "rigid_body_modes", "run_up_response",
    "second_order_excitation", "skew", "static_response", "steady_loads", "stiffness_matrix", "torque_roll_axis",
]
