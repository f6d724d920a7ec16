"""
fwmav-swarm batched C++ engine (thin bindings; see fwmav_swarm.swarm for the API)
"""
from __future__ import annotations
import collections.abc
import numpy
import numpy.typing
import typing
__all__: list[str] = ['AVERAGED_FIELDS', 'DriveMode', 'ENGINE_BUFFERS', 'EVENT_BITS', 'Effect', 'Engine', 'MAX_STRIPS', 'Mode', 'N_EFFECTS', 'N_STATE', 'PARAM_FIELDS', 'PID_GAINS', 'SNAP_FIELDS', 'SNAP_WIDTH', 'STATE_LAYOUT', 'STATE_UNITS', 'VehicleParams', 'WingModel', 'averaged_step', 'close_pairs', 'derivative', 'drag_coefficient', 'flower_rows', 'flowers_at', 'invert_wrench', 'lift_coefficient', 'mocap_fit', 'nearest_in_groups', 'nearest_useful_distance', 'neighbour_rows', 'noisy_euler', 'pid_loops', 'rotational_coefficient', 'thermal_rates', 'thermal_time_to_case_temp', 'turbulence', 'useful_flowers']
class Mode:
    """
    Operating mode of one vehicle (VehicleParams.mode)
    
    Members:
    
      free : 6-DOF free flight
    
      bench : body clamped to a virtual six-axis load cell
    
      prescribed : body clamped, wing flap and pitch imposed as functions of time
    """
    __members__: typing.ClassVar[dict[str, Mode]]
    bench: typing.ClassVar[Mode]
    free: typing.ClassVar[Mode]
    prescribed: typing.ClassVar[Mode]
    @typing.overload
    def __eq__(self, other: Mode) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: Mode) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class WingModel:
    """
    Wing model of one wing (VehicleParams.wing_model)
    
    Members:
    
      plate : rigid wing plate with passive pitch and aerodynamics
    
      proof_mass : pure inertia about the shaft (sec. 3.4): no pitch, no aerodynamics
    """
    __members__: typing.ClassVar[dict[str, WingModel]]
    plate: typing.ClassVar[WingModel]
    proof_mass: typing.ClassVar[WingModel]
    @typing.overload
    def __eq__(self, other: WingModel) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: WingModel) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class DriveMode:
    """
    How the motor voltage is set (Engine.set_drive_all's first array)
    
    Members:
    
      sine : sinusoidal driver input (eq. 6.1)
    
      volts : raw motor terminal volts
    
      current_loop : eq. 6.1 through the closed current loop (sec. 6.2)
    """
    __members__: typing.ClassVar[dict[str, DriveMode]]
    current_loop: typing.ClassVar[DriveMode]
    sine: typing.ClassVar[DriveMode]
    volts: typing.ClassVar[DriveMode]
    @typing.overload
    def __eq__(self, other: DriveMode) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: DriveMode) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class Effect:
    """
    Library effects: index into VehicleParams.effects_on/_p0/_p1
    
    Members:
    
      winding_temp_coeff : p0 = alpha [1/K]: R = R0 (1 + alpha (T_w - T0)) (eq. 3.4)
    
      bushing_friction_heat : p0 = m [W/rpm]: heat m*omega into the case node (sec. 3.6.3)
    
      speed_dependent_convection : p0 = slope [K/W/rpm]: R12 = R12_0 - slope*omega (eq. 3.5)
    
      spring_asymmetry : p0 = a [-]: K = K_s (1 +- a/2) coiling/uncoiling (sec. 5.2)
    
      spring_deflection_limit : p0 = theta_lim [rad], p1 = gain [-]: stiffening past it (sec. 5.2)
    
      gearbox_wear : p0 = w [-]: eta_g -> eta_g (1 - w) (sec. 4.6.6, 5.2)
    
      stroke_plane_compliance : p0 = f_v [Hz], p1 = zeta [-]: vertical wing heave (sec. 2.4)
    
      twist_lift_factor : p0 = lift factor [-], p1 = drag factor [-] (sec. 4.7.1)
    
      wake_capture : p0 = gain [-], p1 = decay [fraction of period] (sec. 2.3)
    
      stopper_rebound : p0 = restitution [-] of the pitch stoppers (sec. 2.4)
    """
    __members__: typing.ClassVar[dict[str, Effect]]
    bushing_friction_heat: typing.ClassVar[Effect]
    gearbox_wear: typing.ClassVar[Effect]
    speed_dependent_convection: typing.ClassVar[Effect]
    spring_asymmetry: typing.ClassVar[Effect]
    spring_deflection_limit: typing.ClassVar[Effect]
    stopper_rebound: typing.ClassVar[Effect]
    stroke_plane_compliance: typing.ClassVar[Effect]
    twist_lift_factor: typing.ClassVar[Effect]
    wake_capture: typing.ClassVar[Effect]
    winding_temp_coeff: typing.ClassVar[Effect]
    @typing.overload
    def __eq__(self, other: Effect) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.SupportsInt | typing.SupportsIndex) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: Effect) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.SupportsInt | typing.SupportsIndex) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class VehicleParams:
    def __init__(self) -> None:
        ...
    @property
    def C1(self) -> float:
        """
        winding node heat capacity [J/K]
        """
    @C1.setter
    def C1(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def C23(self) -> float:
        """
        case node heat capacity [J/K]
        """
    @C23.setter
    def C23(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def C23_heatsink(self) -> float:
        """
        case node heat capacity with heatsink [J/K]
        """
    @C23_heatsink.setter
    def C23_heatsink(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def J_m(self) -> float:
        """
        rotor inertia [kg*m^2]
        """
    @J_m.setter
    def J_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def K_s(self) -> float:
        """
        torsional spring (18 N mm/rad) [N*m/rad]
        """
    @K_s.setter
    def K_s(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def K_w(self) -> float:
        """
        flexure stiffness [N*m/rad]
        """
    @K_w.setter
    def K_w(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def R0(self) -> float:
        """
        winding resistance at T0 [ohm]
        """
    @R0.setter
    def R0(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def R12_0(self) -> float:
        """
        windings -> case at rest [K/W]
        """
    @R12_0.setter
    def R12_0(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def R12_min(self) -> float:
        """
        lower clamp of R12 [K/W]
        """
    @R12_min.setter
    def R12_min(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def R4(self) -> float:
        """
        case -> air [K/W]
        """
    @R4.setter
    def R4(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def R_fin(self) -> float:
        """
        heatsink [K/W]
        """
    @R_fin.setter
    def R_fin(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def T0(self) -> float:
        """
        reference temperature of R0 [degC]
        """
    @T0.setter
    def T0(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def T_amb(self) -> float:
        """
        ambient temperature [degC]
        """
    @T_amb.setter
    def T_amb(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def V_supply(self) -> float:
        """
        motor driver supply [V]
        """
    @V_supply.setter
    def V_supply(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def aero_on(self) -> int:
        """
        aerodynamic forces on the wings (0/1) [-]
        """
    @aero_on.setter
    def aero_on(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def b_m(self) -> typing.Annotated[list[float], "FixedSize(2)"]:
        """
        viscous friction at the output per motor (derived) [N*m*s/rad]
        """
    @b_m.setter
    def b_m(self, arg0: typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(2)"]) -> None:
        ...
    @property
    def b_w(self) -> float:
        """
        flexure damping [N*m*s/rad]
        """
    @b_w.setter
    def b_w(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def body_com(self) -> typing.Annotated[list[float], "FixedSize(3)"]:
        """
        CoM of the core body in the body frame (derived) [m]
        """
    @body_com.setter
    def body_com(self, arg0: typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(3)"]) -> None:
        ...
    @property
    def body_inertia(self) -> typing.Annotated[list[float], "FixedSize(6)"]:
        """
        body inertia about its CoM: xx yy zz xy xz yz (derived) [kg*m^2]
        """
    @body_inertia.setter
    def body_inertia(self, arg0: typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(6)"]) -> None:
        ...
    @property
    def body_mass(self) -> float:
        """
        mass of the non-flapping body (derived) [kg]
        """
    @body_mass.setter
    def body_mass(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def case_limit_c(self) -> float:
        """
        case temperature that raises the case_limit event [degC]
        """
    @case_limit_c.setter
    def case_limit_c(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def cl_ki(self) -> float:
        """
        current-loop integral gain [V/(A*s)]
        """
    @cl_ki.setter
    def cl_ki(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def cl_kp(self) -> float:
        """
        current-loop proportional gain (thesis P = 3) [V/A]
        """
    @cl_kp.setter
    def cl_kp(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def contact_points(self) -> list[float]:
        """
        3 per point, body frame (derived) [m]
        """
    @contact_points.setter
    def contact_points(self, arg0: collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex]) -> None:
        ...
    @property
    def cop_hat(self) -> float:
        """
        chordwise fraction where the forces act [-]
        """
    @cop_hat.setter
    def cop_hat(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def crash_speed(self) -> float:
        """
        normal impact speed that counts as a crash [m/s]
        """
    @crash_speed.setter
    def crash_speed(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def damper_area(self) -> list[float]:
        """
        area per plate (derived) [m^2]
        """
    @damper_area.setter
    def damper_area(self, arg0: collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex]) -> None:
        ...
    @property
    def damper_cd(self) -> float:
        """
        flat-plate drag coefficient [-]
        """
    @damper_cd.setter
    def damper_cd(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def damper_center(self) -> list[float]:
        """
        3 per plate (derived) [m]
        """
    @damper_center.setter
    def damper_center(self, arg0: collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex]) -> None:
        ...
    @property
    def damper_normal(self) -> list[float]:
        """
        3 per plate, unit (derived) [-]
        """
    @damper_normal.setter
    def damper_normal(self, arg0: collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex]) -> None:
        ...
    @property
    def e_stop(self) -> float:
        """
        stopper restitution without the stopper_rebound effect [-]
        """
    @e_stop.setter
    def e_stop(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def effects_on(self) -> typing.Annotated[list[int], "FixedSize(10)"]:
        ...
    @effects_on.setter
    def effects_on(self, arg1: typing.Annotated[collections.abc.Sequence[typing.SupportsInt | typing.SupportsIndex], "FixedSize(10)"]) -> None:
        ...
    @property
    def effects_p0(self) -> typing.Annotated[list[float], "FixedSize(10)"]:
        ...
    @effects_p0.setter
    def effects_p0(self, arg1: typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(10)"]) -> None:
        ...
    @property
    def effects_p1(self) -> typing.Annotated[list[float], "FixedSize(10)"]:
        ...
    @effects_p1.setter
    def effects_p1(self, arg1: typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(10)"]) -> None:
        ...
    @property
    def g(self) -> float:
        """
        gravity [m/s^2]
        """
    @g.setter
    def g(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def gear_eff(self) -> float:
        """
        gearbox efficiency eta_g [-]
        """
    @gear_eff.setter
    def gear_eff(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def gear_ratio(self) -> float:
        """
        gear ratio N_g [-]
        """
    @gear_ratio.setter
    def gear_ratio(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def gravity_on(self) -> int:
        """
        gravity (0/1) [-]
        """
    @gravity_on.setter
    def gravity_on(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def ground_c(self) -> float:
        """
        ground damping per contact point [N*s/m]
        """
    @ground_c.setter
    def ground_c(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def ground_k(self) -> float:
        """
        ground stiffness per contact point [N/m]
        """
    @ground_k.setter
    def ground_k(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def ground_mu(self) -> float:
        """
        ground friction coefficient [-]
        """
    @ground_mu.setter
    def ground_mu(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def heatsink(self) -> int:
        """
        heatsink fitted (0/1) [-]
        """
    @heatsink.setter
    def heatsink(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def hinge(self) -> typing.Annotated[list[float], "FixedSize(3)"]:
        """
        left-wing shaft point; right wing mirrored in y [m]
        """
    @hinge.setter
    def hinge(self, arg0: typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(3)"]) -> None:
        ...
    @property
    def hub_inertia(self) -> float:
        """
        flap-only inertia about the shaft (offset rod, coupler) [kg*m^2]
        """
    @hub_inertia.setter
    def hub_inertia(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def k_a(self) -> typing.Annotated[list[float], "FixedSize(2)"]:
        """
        motor constant per motor [N*m/A]
        """
    @k_a.setter
    def k_a(self, arg0: typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(2)"]) -> None:
        ...
    @property
    def k_stop(self) -> float:
        """
        stopper contact stiffness [N*m/rad]
        """
    @k_stop.setter
    def k_stop(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def mode(self) -> int:
        """
        operating mode (Mode: 0 free, 1 bench, 2 prescribed) [-]
        """
    @mode.setter
    def mode(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def motor_connected(self) -> int:
        """
        0: open circuit, no current and no back-EMF [-]
        """
    @motor_connected.setter
    def motor_connected(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def n_contacts(self) -> int:
        """
        number of ground contact points (derived) [-]
        """
    @n_contacts.setter
    def n_contacts(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def n_damper_plates(self) -> int:
        """
        number of damper plates (derived) [-]
        """
    @n_damper_plates.setter
    def n_damper_plates(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def n_strips(self) -> int:
        """
        number of blade-element strips (derived) [-]
        """
    @n_strips.setter
    def n_strips(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def omega_filter_tau(self) -> float:
        """
        time constant of the effective-speed filter [s]
        """
    @omega_filter_tau.setter
    def omega_filter_tau(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def phi_stop(self) -> float:
        """
        stopper angle (45 deg) [rad]
        """
    @phi_stop.setter
    def phi_stop(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def pitch_inertia(self) -> float:
        """
        plate + added-air inertia about the pitch axis (derived) [kg*m^2]
        """
    @pitch_inertia.setter
    def pitch_inertia(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def pk_freq(self) -> float:
        """
        prescribed flapping frequency [Hz]
        """
    @pk_freq.setter
    def pk_freq(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def pk_phi_amp(self) -> float:
        """
        prescribed pitch amplitude [rad]
        """
    @pk_phi_amp.setter
    def pk_phi_amp(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def pk_phi_sharpness(self) -> float:
        """
        kappa of phi = A tanh(kappa cos)/tanh(kappa) [-]
        """
    @pk_phi_sharpness.setter
    def pk_phi_sharpness(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def pk_theta_amp(self) -> float:
        """
        prescribed flap amplitude (half pk-pk) [rad]
        """
    @pk_theta_amp.setter
    def pk_theta_amp(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def pk_theta_mean(self) -> float:
        """
        prescribed mean flap angle [rad]
        """
    @pk_theta_mean.setter
    def pk_theta_mean(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def proof_mass_inertia(self) -> float:
        """
        inertia of the proof mass about the shaft [kg*m^2]
        """
    @proof_mass_inertia.setter
    def proof_mass_inertia(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def rho(self) -> float:
        """
        air density [kg/m^3]
        """
    @rho.setter
    def rho(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def stoppers_on(self) -> int:
        """
        pitch stoppers (0/1) [-]
        """
    @stoppers_on.setter
    def stoppers_on(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def strip_chord(self) -> list[float]:
        """
        chord of each strip (derived) [m]
        """
    @strip_chord.setter
    def strip_chord(self, arg0: collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex]) -> None:
        ...
    @property
    def strip_dr(self) -> list[float]:
        """
        width of each strip (derived) [m]
        """
    @strip_dr.setter
    def strip_dr(self, arg0: collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex]) -> None:
        ...
    @property
    def strip_r(self) -> list[float]:
        """
        distance of each strip centre from the shaft axis (derived) [m]
        """
    @strip_r.setter
    def strip_r(self, arg0: collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex]) -> None:
        ...
    @property
    def winding_limit_c(self) -> float:
        """
        winding temperature that raises winding_limit [degC]
        """
    @winding_limit_c.setter
    def winding_limit_c(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def wing_com(self) -> typing.Annotated[list[float], "FixedSize(3)"]:
        """
        wing-plate CoM in wing coordinates span, chord, normal (derived) [m]
        """
    @wing_com.setter
    def wing_com(self, arg0: typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(3)"]) -> None:
        ...
    @property
    def wing_inertia(self) -> typing.Annotated[list[float], "FixedSize(6)"]:
        """
        wing plate about its CoM: ss cc nn sc sn cn (derived) [kg*m^2]
        """
    @wing_inertia.setter
    def wing_inertia(self, arg0: typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(6)"]) -> None:
        ...
    @property
    def wing_mass(self) -> float:
        """
        mass of the moving wing plate (derived) [kg]
        """
    @wing_mass.setter
    def wing_mass(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def wing_model(self) -> typing.Annotated[list[int], "FixedSize(2)"]:
        """
        wing model per wing (WingModel: 0 plate, 1 proof mass) [-]
        """
    @wing_model.setter
    def wing_model(self, arg0: typing.Annotated[collections.abc.Sequence[typing.SupportsInt | typing.SupportsIndex], "FixedSize(2)"]) -> None:
        ...
    @property
    def x0_hat(self) -> float:
        """
        pitch axis as fraction of chord from the leading edge [-]
        """
    @x0_hat.setter
    def x0_hat(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class Engine:
    max_lanes: typing.ClassVar[int]  # value = 8
    def __init__(self, params: collections.abc.Sequence[VehicleParams], dt: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    def compute_outputs(self, threads: typing.SupportsInt | typing.SupportsIndex = 0) -> None:
        ...
    def energy(self, i: typing.SupportsInt | typing.SupportsIndex) -> float:
        """
        mechanical energy of vehicle i [J]
        """
    def params(self, i: typing.SupportsInt | typing.SupportsIndex) -> VehicleParams:
        """
        a copy of vehicle i's parameters
        """
    def reset_accumulators(self) -> None:
        ...
    def reset_vehicle(self, i: typing.SupportsInt | typing.SupportsIndex, pos: typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(3)"]) -> None:
        """
        vehicle i to rest, upright at pos [m], wings at zero, motors at ambient
        """
    def set_drive(self, i: typing.SupportsInt | typing.SupportsIndex, raw: typing.SupportsInt | typing.SupportsIndex, vpp: typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(2)"], vb: typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(2)"], freq: typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(2)"], phase: typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(2)"], v_raw: typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(2)"], wind: typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(3)"]) -> None:
        """
        drive of vehicle i; raw: DriveMode code (0 sine, 1 volts, 2 current loop)
        """
    def set_drive_all(self, raw: typing.Annotated[numpy.typing.ArrayLike, numpy.int32], vpp: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], vb: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], freq: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], phase: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], v_raw: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], wind: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> None:
        """
        drive of every vehicle: raw (N,) DriveMode codes, vpp/vb/freq/phase/v_raw (N,2), wind (N,3)
        """
    def set_params(self, i: typing.SupportsInt | typing.SupportsIndex, params: VehicleParams) -> None:
        ...
    def step(self, k: typing.SupportsInt | typing.SupportsIndex, threads: typing.SupportsInt | typing.SupportsIndex = 0) -> None:
        ...
    def step_sampled(self, k: typing.SupportsInt | typing.SupportsIndex, at: collections.abc.Sequence[typing.SupportsInt | typing.SupportsIndex], threads: typing.SupportsInt | typing.SupportsIndex = 0) -> numpy.typing.NDArray[numpy.float64]:
        """
        step(k) with a snapshot (time, pos, quat, omega, theta, phi, T_case, current; SNAP_FIELDS) of every vehicle after each substep count in `at`: returns (len(at), N, SNAP_WIDTH)
        """
    @property
    def T_c(self) -> numpy.ndarray:
        """
        case temperature L, R [degC]
        """
    @property
    def T_w(self) -> numpy.ndarray:
        """
        winding temperature L, R [degC]
        """
    @property
    def acc_abs_theta_dot(self) -> numpy.ndarray:
        """
        integral of |theta_dot| [rad]
        """
    @property
    def acc_current_sq(self) -> numpy.ndarray:
        """
        integral of current^2 [A^2*s]
        """
    @property
    def acc_lc_force(self) -> numpy.ndarray:
        """
        integral of lc_force [N*s]
        """
    @property
    def acc_lc_torque(self) -> numpy.ndarray:
        """
        integral of lc_torque [N*m*s]
        """
    @property
    def acc_p_aero(self) -> numpy.ndarray:
        """
        integral of p_aero [J]
        """
    @property
    def acc_p_elec(self) -> numpy.ndarray:
        """
        integral of p_elec [J]
        """
    @property
    def acc_time(self) -> numpy.ndarray:
        """
        integrated time [s]
        """
    @property
    def acc_wing_force(self) -> numpy.ndarray:
        """
        integral of wing_force [N*s]
        """
    @property
    def active(self) -> numpy.ndarray:
        """
        1 while integrated, 0 once diverged
        """
    @property
    def cl_i_meas(self) -> numpy.ndarray:
        """
        current loop: last sensed current [A]
        """
    @property
    def cl_i_ref(self) -> numpy.ndarray:
        """
        current loop: last set point V_cmd/R0 [A]
        """
    @property
    def cl_integral(self) -> numpy.ndarray:
        """
        current loop: integral of the current error [A*s]
        """
    @property
    def cl_voltage(self) -> numpy.ndarray:
        """
        current loop: voltage held over the last substep [V]
        """
    @property
    def current(self) -> numpy.ndarray:
        """
        motor current [A]
        """
    @property
    def drive_phase(self) -> numpy.ndarray:
        """
        drive oscillator phase L, R [rad]
        """
    @property
    def dt(self) -> float:
        ...
    @dt.setter
    def dt(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def events(self) -> numpy.ndarray:
        """
        event bits per vehicle (EVENT_BITS)
        """
    @property
    def heave(self) -> numpy.ndarray:
        """
        vertical wing heave (stroke_plane_compliance) L, R [m]
        """
    @property
    def heave_dot(self) -> numpy.ndarray:
        """
        vertical wing heave rate L, R [m/s]
        """
    @property
    def lanes(self) -> int:
        """
        vehicles integrated together in SIMD lanes: 1 or Engine.max_lanes (a speed setting; the trajectories do not depend on it)
        """
    @lanes.setter
    def lanes(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def lc_force(self) -> numpy.ndarray:
        """
        bench: force on the load cell, tared [N]
        """
    @property
    def lc_torque(self) -> numpy.ndarray:
        """
        bench: torque about the body origin, tared [N*m]
        """
    @property
    def motor_torque(self) -> numpy.ndarray:
        """
        actuator torque at the output [N*m]
        """
    @property
    def n(self) -> int:
        ...
    @property
    def omega(self) -> numpy.ndarray:
        """
        angular velocity in body coordinates [rad/s]
        """
    @property
    def omega_eff(self) -> numpy.ndarray:
        """
        filtered |thetadot| (effective speed) L, R [rpm]
        """
    @property
    def p_aero(self) -> numpy.ndarray:
        """
        aerodynamic power of both wings [W]
        """
    @property
    def p_elec(self) -> numpy.ndarray:
        """
        electrical power V*I [W]
        """
    @property
    def phi(self) -> numpy.ndarray:
        """
        pitch angle L, R [rad]
        """
    @property
    def phi_dot(self) -> numpy.ndarray:
        """
        pitch rate L, R [rad/s]
        """
    @property
    def pos(self) -> numpy.ndarray:
        """
        world position of the body-frame origin [m]
        """
    @property
    def quat(self) -> numpy.ndarray:
        """
        attitude quaternion w, x, y, z (body -> world) [-]
        """
    @property
    def theta(self) -> numpy.ndarray:
        """
        flap angle L, R [rad]
        """
    @property
    def theta_dot(self) -> numpy.ndarray:
        """
        flap rate L, R [rad/s]
        """
    @property
    def time(self) -> numpy.ndarray:
        """
        simulated time [s]
        """
    @property
    def vel(self) -> numpy.ndarray:
        """
        velocity of the origin in body coordinates [m/s]
        """
    @property
    def voltage(self) -> numpy.ndarray:
        """
        motor terminal voltage [V]
        """
    @property
    def wake_t_rev(self) -> numpy.ndarray:
        """
        time of the last stroke reversal per wing [s]
        """
    @property
    def wing_force(self) -> numpy.ndarray:
        """
        aerodynamic force per wing, body frame (L xyz, R xyz) [N]
        """
def averaged_step(arrays: dict, k: typing.SupportsInt | typing.SupportsIndex, dt: typing.SupportsFloat | typing.SupportsIndex, n_sub: typing.SupportsInt | typing.SupportsIndex, at: typing.Annotated[numpy.typing.ArrayLike, numpy.int64], threads: typing.SupportsInt | typing.SupportsIndex = 0) -> numpy.typing.NDArray[numpy.float64]:
    """
    One control period of N averaged-fidelity vehicles in place (cpp/include/fwmav/averaged.hpp): arrays holds every AVERAGED_FIELDS entry as a C-contiguous float64 (N, width) array, 'contacts' (N, C, 3) float64, 'events' and 'active' (N,) int64; k substeps of dt as n_sub equal steps; returns the snapshots after each substep count in `at`, (len(at), N, SNAP_WIDTH)
    """
def close_pairs(points: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], group: typing.Annotated[numpy.typing.ArrayLike, numpy.int64], r2: typing.SupportsFloat | typing.SupportsIndex) -> numpy.typing.NDArray[numpy.int64]:
    """
    (pairs, 2) int64: rows a < b of points (n, 3) [m] in the same group (group (n,) ascending) at squared distance <= r2 [m^2], in row order (cpp/include/fwmav/neighbours.hpp)
    """
def derivative(params: VehicleParams, drive: dict, t: typing.SupportsFloat | typing.SupportsIndex, x: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], wake_t_rev: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> tuple[numpy.typing.NDArray[numpy.float64], dict]:
    """
    Single state derivative (for tests against the NumPy reference): returns (dx, outputs dict). drive: dict with optional raw (DriveMode or its int), vpp, vb, freq, phase, v_raw (2 each), wind (3).
    """
def drag_coefficient(alpha_rad: typing.SupportsFloat | typing.SupportsIndex) -> float:
    """
    C_D of Dickinson et al. 1999 (eq. 2.8)
    """
def flower_rows(idx: typing.Annotated[numpy.typing.ArrayLike, numpy.int64], fbase: typing.Annotated[numpy.typing.ArrayLike, numpy.int64], visit_points: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], pos: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], pollinated: typing.Annotated[numpy.typing.ArrayLike, numpy.uint8], pollen: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], capacity: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], useful: typing.Annotated[numpy.typing.ArrayLike, numpy.uint8], species: typing.Annotated[numpy.typing.ArrayLike, numpy.int64], n_species: typing.SupportsInt | typing.SupportsIndex, slots: typing.SupportsInt | typing.SupportsIndex) -> numpy.typing.NDArray[numpy.float64]:
    """
    (rows, slots, 7 + n_species): the observations' flower rows of the flowers idx (rows, k) of each row's copy (cpp/include/fwmav/neighbours.hpp)
    """
def flowers_at(pos: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], mask: typing.Annotated[numpy.typing.ArrayLike, numpy.uint8] | None, flower_pos: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], radius: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], fbase: typing.Annotated[numpy.typing.ArrayLike, numpy.int64], count: typing.SupportsInt | typing.SupportsIndex, x_order: typing.Annotated[numpy.typing.ArrayLike, numpy.int64], x_sorted: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], cut: typing.SupportsFloat | typing.SupportsIndex, hover: typing.SupportsFloat | typing.SupportsIndex, vertical_tolerance: typing.SupportsFloat | typing.SupportsIndex) -> numpy.typing.NDArray[numpy.int64]:
    """
    (rows,) int64: per vehicle row (pos (rows, 3) [m]; mask (rows,) or None), the flower of its copy (fbase[r] .. fbase[r] + count - 1 of flower_pos (F, 3) [m], radius (F,) [m]) nearest horizontally whose visit zone holds it (index within the copy), -1 for none; x_order, x_sorted: each copy's flowers sorted by x, cut >= every radius [m] (cpp/include/fwmav/neighbours.hpp)
    """
def invert_wrench(coef: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], target: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], points_vpp: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], points_vb: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], extrapolate_vpp: typing.SupportsFloat | typing.SupportsIndex, extrapolate_vb: typing.SupportsFloat | typing.SupportsIndex, v_trim: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], iterations: typing.SupportsInt | typing.SupportsIndex, group_size: typing.SupportsInt | typing.SupportsIndex = 0) -> tuple[numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.bool], numpy.typing.NDArray[numpy.bool]]:
    """
    Calibration.invert's commands: (x (N, 3) = (V_pp,L, V_pp,R, V_b) [V], achieved wrench (N, 3), outside (N,), saturated (N,)) for the target wrench (N, 3) [N, N m, N m] on the calibrated surfaces coef (N, 2, 3, 6) inside the box of the calibration grid points_vpp, points_vb (N, 2, P) widened by the extrapolation [V], by projected Newton steps from the trim (cpp/include/fwmav/inversion.hpp); group_size: agents per group with its own early exit (0: one group)
    """
def lift_coefficient(alpha_rad: typing.SupportsFloat | typing.SupportsIndex) -> float:
    """
    C_L of Dickinson et al. 1999 (eq. 2.8)
    """
def mocap_fit(times: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], count: typing.Annotated[numpy.typing.ArrayLike, numpy.int64], pos: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], eul: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], t: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], latency: typing.SupportsFloat | typing.SupportsIndex, fit_window: typing.SupportsFloat | typing.SupportsIndex, keep: typing.SupportsFloat | typing.SupportsIndex) -> tuple[numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.bool]]:
    """
    (p0, vp, e0, ve (E N, 3), t_new (E,), valid (E,) bool): the mocap estimator's fit of E copies' frame rings (times (E, K) [s] by slot, count (E,) frames stored, pos and eul (K, E, N, 3) by slot) at times t (E,) [s], bit for bit as sensing.Sensors.read (cpp/include/fwmav/mocap.hpp)
    """
def nearest_in_groups(query: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], points: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], start: typing.Annotated[numpy.typing.ArrayLike, numpy.int64], count: typing.SupportsInt | typing.SupportsIndex, k: typing.SupportsInt | typing.SupportsIndex, self: typing.Annotated[numpy.typing.ArrayLike, numpy.int64] | None = None, point_ok: typing.Annotated[numpy.typing.ArrayLike, numpy.uint8] | None = None, prefer: typing.Annotated[numpy.typing.ArrayLike, numpy.uint8] | None = None, limit: typing.Annotated[numpy.typing.ArrayLike, numpy.int64] | None = None) -> numpy.typing.NDArray[numpy.int64]:
    """
    (rows, k) int64: per query row (rows, 3) [m], the k nearest of the points start[r] .. start[r] + count - 1 (indices 0..count-1 within the group, -1 padding), without self[r] and points whose point_ok is 0, preferred (prefer (rows, count)) first, then by distance, then by index; at most limit[r] (cpp/include/fwmav/neighbours.hpp)
    """
def nearest_useful_distance(pos: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], points: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], fbase: typing.Annotated[numpy.typing.ArrayLike, numpy.int64], count: typing.SupportsInt | typing.SupportsIndex, useful: typing.Annotated[numpy.typing.ArrayLike, numpy.uint8]) -> numpy.typing.NDArray[numpy.float64]:
    """
    (rows,) [m]: distance from each row of pos (rows, 3) to the nearest point fbase[r] + j with useful[r, j] (useful (rows, count)), NaN where none (cpp/include/fwmav/neighbours.hpp)
    """
def neighbour_rows(nb: typing.Annotated[numpy.typing.ArrayLike, numpy.int64], start: typing.Annotated[numpy.typing.ArrayLike, numpy.int64], pos: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], vel: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], slots: typing.SupportsInt | typing.SupportsIndex) -> numpy.typing.NDArray[numpy.float64]:
    """
    (rows, slots, 7): the observations' vehicle rows of the neighbours nb (rows, k; -1 none) of each row, start[r] + nb the rows of pos (rows, 3) [m] and vel (rows, 3) [m/s] (cpp/include/fwmav/neighbours.hpp)
    """
def noisy_euler(quat: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], rot: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> numpy.typing.NDArray[numpy.float64]:
    """
    (n, 3) roll, pitch, yaw [rad] (Z-Y-X) of the attitudes quat (n, 4) rotated by the body-frame rotation vectors rot (n, 3) [rad] (cpp/include/fwmav/mocap.hpp)
    """
def pid_loops(setpoint: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], sp_vel: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], pos: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], vel: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], euler: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], euler_rate: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], att_offset: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], dt: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], mass: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], gains: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], int_xy: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], int_att: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], int_z: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], gravity: typing.SupportsFloat | typing.SupportsIndex) -> tuple[numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.float64]]:
    """
    (F_z (n,) [N], tau_x, tau_y (n,) [N m], int_xy (n, 2), int_att (n, 2), int_z (n,)): the controller's PID loops for n agents (Controller.update; gains (21, n) in PID_GAINS order; gravity [m/s^2]), the integrators advanced (cpp/include/fwmav/pid.hpp)
    """
def rotational_coefficient(x0_hat: typing.SupportsFloat | typing.SupportsIndex) -> float:
    """
    C_rot = pi (0.75 - x0_hat) (eq. 2.10)
    """
def thermal_rates(params: VehicleParams, current: typing.SupportsFloat | typing.SupportsIndex, speed_rpm: typing.SupportsFloat | typing.SupportsIndex, T_w: typing.SupportsFloat | typing.SupportsIndex, T_c: typing.SupportsFloat | typing.SupportsIndex) -> tuple[float, float]:
    """
    (dT_w/dt, dT_c/dt) [K/s] of one motor's thermal nodes (eq. 3.3-3.5)
    """
def thermal_time_to_case_temp(params: VehicleParams, current_rms: typing.SupportsFloat | typing.SupportsIndex, speed_rpm: typing.SupportsFloat | typing.SupportsIndex, T_stop: typing.SupportsFloat | typing.SupportsIndex, t_end: typing.SupportsFloat | typing.SupportsIndex, dt: typing.SupportsFloat | typing.SupportsIndex) -> float:
    """
    Time [s] for the case to reach T_stop at a constant RMS current [A] and speed [rpm], or -1
    """
def turbulence(rows: typing.Annotated[numpy.typing.ArrayLike, numpy.int64], pos: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], t: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], steady: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], k: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], a: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], w: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], phase: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], t_scale: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> numpy.typing.NDArray[numpy.float64]:
    """
    (sum(rows), 3) [m/s] turbulence of E fields of M modes at their rows of pos [m] and times t (E,) [s] (cpp/include/fwmav/turbulence.hpp)
    """
def useful_flowers(idx: typing.Annotated[numpy.typing.ArrayLike, numpy.int64] | None, fbase: typing.Annotated[numpy.typing.ArrayLike, numpy.int64], n_flowers: typing.SupportsInt | typing.SupportsIndex, load: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], load_mixed: typing.Annotated[numpy.typing.ArrayLike, numpy.uint8], load_source: typing.Annotated[numpy.typing.ArrayLike, numpy.int64], latched: typing.Annotated[numpy.typing.ArrayLike, numpy.uint8], dwell_flower: typing.Annotated[numpy.typing.ArrayLike, numpy.int64], room: typing.Annotated[numpy.typing.ArrayLike, numpy.uint8], species: typing.Annotated[numpy.typing.ArrayLike, numpy.int64], pollinated: typing.Annotated[numpy.typing.ArrayLike, numpy.uint8], pollen: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> numpy.typing.NDArray[numpy.bool]:
    """
    (rows, K) bool: TaskModel.useful_flowers for the flowers idx (rows, K) of each row's copy (None: all n_flowers of them) (cpp/include/fwmav/neighbours.hpp)
    """
AVERAGED_FIELDS: dict = {'mass': (1, 'kg', 'flight mass', 'param'), 'inertia': (3, 'kg m^2', 'principal inertia, body plus stroke-averaged wings', 'param'), 'force_damping': (9, 'N/(m/s)', 'd F_body / d v_air,body, row-major 3 x 3', 'param'), 'torque_velocity': (9, 'N m/(m/s)', 'd tau_body / d v_air,body, row-major 3 x 3', 'param'), 'rate_damping': (3, 'N m/(rad/s)', 'd tau / d omega per body axis (negative)', 'param'), 'gravity': (1, 'm/s^2', 'g (0 with gravity off)', 'param'), 'rest_height': (1, 'm', 'CoM height resting upright on the ground', 'param'), 'crash_speed': (1, 'm/s', 'sink speed at first contact above which it is a crash', 'param'), 'wrench_coef': (36, 'N, N m', 'calibration map per wing: (F_z, tau_x, tau_y) x 6 quadratic coefficients', 'param'), 'vpp_lo': (2, 'V', 'bottom of the calibrated V_pp range per wing', 'param'), 'low_exponent': (1, '-', 'below the range the wrench falls off as (V_pp / V_pp,lo)^k', 'param'), 'flight_lift': (1, '-', 'free-flight / bench lift at the trim drive (scales F_z)', 'param'), 'current_sq_coef': (12, 'A^2', 'stroke-mean I^2 per wing, 6 quadratic coefficients', 'param'), 'p_elec_coef': (12, 'W', 'stroke-mean electrical power per motor, 6 quadratic coefficients', 'param'), 'omega_eff_coef': (12, 'rpm', 'effective motor speed per motor, 6 quadratic coefficients', 'param'), 'R0': (1, 'ohm', 'winding resistance at T0', 'param'), 'T0': (1, 'degC', 'reference temperature of R0', 'param'), 'T_amb': (1, 'degC', 'ambient temperature', 'param'), 'alpha': (1, '1/K', 'winding resistance temperature coefficient (0 with the effect off)', 'param'), 'R12_0': (1, 'K/W', 'winding-to-case thermal resistance at rest', 'param'), 'convection': (1, 'K/W/rpm', 'its fall with the effective speed (0 with the effect off)', 'param'), 'R12_min': (1, 'K/W', 'its floor', 'param'), 'C1': (1, 'J/K', 'winding heat capacity', 'param'), 'bushing_heat': (1, 'W/rpm', 'bushing friction heat into the case (0 with the effect off)', 'param'), 'R_case': (1, 'K/W', "case-to-ambient thermal resistance (with the heat sink's fins if fitted)", 'param'), 'C23': (1, 'J/K', 'case heat capacity (with the heat sink if fitted)', 'param'), 'case_limit': (1, 'degC', 'case temperature of the case_limit event', 'param'), 'winding_limit': (1, 'degC', 'winding temperature of the winding_limit event', 'param'), 'vpp': (2, 'V', 'commanded peak-to-peak drive amplitude per wing', 'input'), 'vb': (2, 'V', 'commanded driver bias per wing (2.5 = neutral)', 'input'), 'wind': (3, 'm/s', 'air velocity at the vehicle, world frame', 'input'), 'pos': (3, 'm', 'CoM position, world frame', 'state'), 'vel': (3, 'm/s', 'CoM velocity, body frame', 'state'), 'omega': (3, 'rad/s', 'body rates', 'state'), 'quat': (4, '-', 'attitude w, x, y, z (body to world)', 'state'), 'T_winding': (2, 'degC', 'winding temperature per motor', 'state'), 'T_case': (2, 'degC', 'case temperature per motor', 'state'), 'time': (1, 's', 'simulated time', 'state'), 'current': (2, 'A', 'stroke-rms motor current of the held commands', 'state'), 'p_elec': (2, 'W', 'stroke-mean electrical power of the held commands', 'state'), 'omega_eff': (2, 'rpm', 'effective motor speed of the held commands', 'state'), 'acc_time': (1, 's', 'accumulated integration time (means)', 'state'), 'acc_p_elec': (2, 'J', 'accumulated electrical energy per motor', 'state'), 'acc_current_sq': (2, 'A^2 s', 'accumulated I^2 dt per motor', 'state')}
ENGINE_BUFFERS: dict = {'pos': (3, 'm', 'world position of the body-frame origin'), 'quat': (4, '-', 'attitude quaternion w, x, y, z (body -> world)'), 'vel': (3, 'm/s', 'velocity of the origin in body coordinates'), 'omega': (3, 'rad/s', 'angular velocity in body coordinates'), 'theta': (2, 'rad', 'flap angle L, R'), 'phi': (2, 'rad', 'pitch angle L, R'), 'theta_dot': (2, 'rad/s', 'flap rate L, R'), 'phi_dot': (2, 'rad/s', 'pitch rate L, R'), 'T_w': (2, 'degC', 'winding temperature L, R'), 'T_c': (2, 'degC', 'case temperature L, R'), 'omega_eff': (2, 'rpm', 'filtered |thetadot| (effective speed) L, R'), 'drive_phase': (2, 'rad', 'drive oscillator phase L, R'), 'heave': (2, 'm', 'vertical wing heave (stroke_plane_compliance) L, R'), 'heave_dot': (2, 'm/s', 'vertical wing heave rate L, R'), 'time': (1, 's', 'simulated time'), 'wake_t_rev': (2, 's', 'time of the last stroke reversal per wing'), 'cl_integral': (2, 'A*s', 'current loop: integral of the current error'), 'cl_voltage': (2, 'V', 'current loop: voltage held over the last substep'), 'cl_i_ref': (2, 'A', 'current loop: last set point V_cmd/R0'), 'cl_i_meas': (2, 'A', 'current loop: last sensed current'), 'voltage': (2, 'V', 'motor terminal voltage'), 'current': (2, 'A', 'motor current'), 'p_elec': (2, 'W', 'electrical power V*I'), 'motor_torque': (2, 'N*m', 'actuator torque at the output'), 'p_aero': (1, 'W', 'aerodynamic power of both wings'), 'lc_force': (3, 'N', 'bench: force on the load cell, tared'), 'lc_torque': (3, 'N*m', 'bench: torque about the body origin, tared'), 'wing_force': (6, 'N', 'aerodynamic force per wing, body frame (L xyz, R xyz)'), 'acc_time': (1, 's', 'integrated time'), 'acc_lc_force': (3, 'N*s', 'integral of lc_force'), 'acc_lc_torque': (3, 'N*m*s', 'integral of lc_torque'), 'acc_wing_force': (6, 'N*s', 'integral of wing_force'), 'acc_p_elec': (2, 'J', 'integral of p_elec'), 'acc_current_sq': (2, 'A^2*s', 'integral of current^2'), 'acc_abs_theta_dot': (2, 'rad', 'integral of |theta_dot|'), 'acc_p_aero': (1, 'J', 'integral of p_aero'), 'events': (1, 'bits', 'event bits per vehicle (EVENT_BITS)'), 'active': (1, '-', '1 while integrated, 0 once diverged')}
EVENT_BITS: dict = {'diverged': 1, 'case_limit': 2, 'winding_limit': 4, 'ground_contact': 8, 'landed': 16, 'crashed': 32, 'stopper_hit': 64}
MAX_STRIPS: int = 32
N_EFFECTS: int = 10
N_STATE: int = 33
PARAM_FIELDS: dict = {'mode': {'type': 'int', 'unit': '-', 'doc': 'operating mode (Mode: 0 free, 1 bench, 2 prescribed)', 'default': 0}, 'wing_model': {'type': 'int[2]', 'unit': '-', 'doc': 'wing model per wing (WingModel: 0 plate, 1 proof mass)', 'default': [0, 0]}, 'aero_on': {'type': 'int', 'unit': '-', 'doc': 'aerodynamic forces on the wings (0/1)', 'default': 1}, 'motor_connected': {'type': 'int', 'unit': '-', 'doc': '0: open circuit, no current and no back-EMF', 'default': 1}, 'gravity_on': {'type': 'int', 'unit': '-', 'doc': 'gravity (0/1)', 'default': 1}, 'stoppers_on': {'type': 'int', 'unit': '-', 'doc': 'pitch stoppers (0/1)', 'default': 1}, 'rho': {'type': 'double', 'unit': 'kg/m^3', 'doc': 'air density', 'default': 1.2}, 'g': {'type': 'double', 'unit': 'm/s^2', 'doc': 'gravity', 'default': 9.81}, 'T_amb': {'type': 'double', 'unit': 'degC', 'doc': 'ambient temperature', 'default': 25.0}, 'body_mass': {'type': 'double', 'unit': 'kg', 'doc': 'mass of the non-flapping body (derived)', 'default': 0.0}, 'body_com': {'type': 'double[3]', 'unit': 'm', 'doc': 'CoM of the core body in the body frame (derived)', 'default': [0.0, 0.0, 0.0]}, 'body_inertia': {'type': 'double[6]', 'unit': 'kg*m^2', 'doc': 'body inertia about its CoM: xx yy zz xy xz yz (derived)', 'default': [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]}, 'hinge': {'type': 'double[3]', 'unit': 'm', 'doc': 'left-wing shaft point; right wing mirrored in y', 'default': [0.0, 0.004, 0.01]}, 'n_strips': {'type': 'int', 'unit': '-', 'doc': 'number of blade-element strips (derived)', 'default': 0}, 'strip_r': {'type': 'list[double]', 'unit': 'm', 'doc': 'distance of each strip centre from the shaft axis (derived)', 'default': list()}, 'strip_chord': {'type': 'list[double]', 'unit': 'm', 'doc': 'chord of each strip (derived)', 'default': list()}, 'strip_dr': {'type': 'list[double]', 'unit': 'm', 'doc': 'width of each strip (derived)', 'default': list()}, 'x0_hat': {'type': 'double', 'unit': '-', 'doc': 'pitch axis as fraction of chord from the leading edge', 'default': 0.0}, 'cop_hat': {'type': 'double', 'unit': '-', 'doc': 'chordwise fraction where the forces act', 'default': 0.5}, 'wing_mass': {'type': 'double', 'unit': 'kg', 'doc': 'mass of the moving wing plate (derived)', 'default': 0.0}, 'wing_com': {'type': 'double[3]', 'unit': 'm', 'doc': 'wing-plate CoM in wing coordinates span, chord, normal (derived)', 'default': [0.0, 0.0, 0.0]}, 'wing_inertia': {'type': 'double[6]', 'unit': 'kg*m^2', 'doc': 'wing plate about its CoM: ss cc nn sc sn cn (derived)', 'default': [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]}, 'hub_inertia': {'type': 'double', 'unit': 'kg*m^2', 'doc': 'flap-only inertia about the shaft (offset rod, coupler)', 'default': 6e-08}, 'proof_mass_inertia': {'type': 'double', 'unit': 'kg*m^2', 'doc': 'inertia of the proof mass about the shaft', 'default': 0.0}, 'pitch_inertia': {'type': 'double', 'unit': 'kg*m^2', 'doc': 'plate + added-air inertia about the pitch axis (derived)', 'default': 0.0}, 'gear_ratio': {'type': 'double', 'unit': '-', 'doc': 'gear ratio N_g', 'default': 25.0}, 'gear_eff': {'type': 'double', 'unit': '-', 'doc': 'gearbox efficiency eta_g', 'default': 0.6}, 'k_a': {'type': 'double[2]', 'unit': 'N*m/A', 'doc': 'motor constant per motor', 'default': [0.000944, 0.000944]}, 'R0': {'type': 'double', 'unit': 'ohm', 'doc': 'winding resistance at T0', 'default': 12.5}, 'T0': {'type': 'double', 'unit': 'degC', 'doc': 'reference temperature of R0', 'default': 25.0}, 'J_m': {'type': 'double', 'unit': 'kg*m^2', 'doc': 'rotor inertia', 'default': 1.02e-09}, 'b_m': {'type': 'double[2]', 'unit': 'N*m*s/rad', 'doc': 'viscous friction at the output per motor (derived)', 'default': [0.0, 0.0]}, 'K_s': {'type': 'double', 'unit': 'N*m/rad', 'doc': 'torsional spring (18 N mm/rad)', 'default': 0.018000000000000002}, 'V_supply': {'type': 'double', 'unit': 'V', 'doc': 'motor driver supply', 'default': 17.5}, 'cl_kp': {'type': 'double', 'unit': 'V/A', 'doc': 'current-loop proportional gain (thesis P = 3)', 'default': 3.0}, 'cl_ki': {'type': 'double', 'unit': 'V/(A*s)', 'doc': 'current-loop integral gain', 'default': 12500.0}, 'K_w': {'type': 'double', 'unit': 'N*m/rad', 'doc': 'flexure stiffness', 'default': 0.00025}, 'b_w': {'type': 'double', 'unit': 'N*m*s/rad', 'doc': 'flexure damping', 'default': 1e-07}, 'phi_stop': {'type': 'double', 'unit': 'rad', 'doc': 'stopper angle (45 deg)', 'default': 0.7853981633974483}, 'k_stop': {'type': 'double', 'unit': 'N*m/rad', 'doc': 'stopper contact stiffness', 'default': 0.05}, 'e_stop': {'type': 'double', 'unit': '-', 'doc': 'stopper restitution without the stopper_rebound effect', 'default': 0.05}, 'C1': {'type': 'double', 'unit': 'J/K', 'doc': 'winding node heat capacity', 'default': 0.057}, 'C23': {'type': 'double', 'unit': 'J/K', 'doc': 'case node heat capacity', 'default': 0.381}, 'C23_heatsink': {'type': 'double', 'unit': 'J/K', 'doc': 'case node heat capacity with heatsink', 'default': 0.762}, 'R12_0': {'type': 'double', 'unit': 'K/W', 'doc': 'windings -> case at rest', 'default': 33.29}, 'R12_min': {'type': 'double', 'unit': 'K/W', 'doc': 'lower clamp of R12', 'default': 1.0}, 'R4': {'type': 'double', 'unit': 'K/W', 'doc': 'case -> air', 'default': 154.76}, 'R_fin': {'type': 'double', 'unit': 'K/W', 'doc': 'heatsink', 'default': 467.38}, 'heatsink': {'type': 'int', 'unit': '-', 'doc': 'heatsink fitted (0/1)', 'default': 0}, 'omega_filter_tau': {'type': 'double', 'unit': 's', 'doc': 'time constant of the effective-speed filter', 'default': 0.1}, 'case_limit_c': {'type': 'double', 'unit': 'degC', 'doc': 'case temperature that raises the case_limit event', 'default': 80.0}, 'winding_limit_c': {'type': 'double', 'unit': 'degC', 'doc': 'winding temperature that raises winding_limit', 'default': 105.0}, 'n_damper_plates': {'type': 'int', 'unit': '-', 'doc': 'number of damper plates (derived)', 'default': 0}, 'damper_center': {'type': 'list[double]', 'unit': 'm', 'doc': '3 per plate (derived)', 'default': list()}, 'damper_normal': {'type': 'list[double]', 'unit': '-', 'doc': '3 per plate, unit (derived)', 'default': list()}, 'damper_area': {'type': 'list[double]', 'unit': 'm^2', 'doc': 'area per plate (derived)', 'default': list()}, 'damper_cd': {'type': 'double', 'unit': '-', 'doc': 'flat-plate drag coefficient', 'default': 1.28}, 'n_contacts': {'type': 'int', 'unit': '-', 'doc': 'number of ground contact points (derived)', 'default': 0}, 'contact_points': {'type': 'list[double]', 'unit': 'm', 'doc': '3 per point, body frame (derived)', 'default': list()}, 'ground_k': {'type': 'double', 'unit': 'N/m', 'doc': 'ground stiffness per contact point', 'default': 50.0}, 'ground_c': {'type': 'double', 'unit': 'N*s/m', 'doc': 'ground damping per contact point', 'default': 0.5}, 'ground_mu': {'type': 'double', 'unit': '-', 'doc': 'ground friction coefficient', 'default': 0.6}, 'crash_speed': {'type': 'double', 'unit': 'm/s', 'doc': 'normal impact speed that counts as a crash', 'default': 1.0}, 'pk_freq': {'type': 'double', 'unit': 'Hz', 'doc': 'prescribed flapping frequency', 'default': 21.0}, 'pk_theta_amp': {'type': 'double', 'unit': 'rad', 'doc': 'prescribed flap amplitude (half pk-pk)', 'default': 1.15191730631626}, 'pk_theta_mean': {'type': 'double', 'unit': 'rad', 'doc': 'prescribed mean flap angle', 'default': 0.0}, 'pk_phi_amp': {'type': 'double', 'unit': 'rad', 'doc': 'prescribed pitch amplitude', 'default': 0.785398163397448}, 'pk_phi_sharpness': {'type': 'double', 'unit': '-', 'doc': 'kappa of phi = A tanh(kappa cos)/tanh(kappa)', 'default': 3.0}}
PID_GAINS: tuple = ('roll_p', 'roll_i', 'roll_d', 'pitch_p', 'pitch_i', 'pitch_d', 'z_p', 'z_i', 'z_d', 'fwd_p', 'fwd_i', 'fwd_d', 'lat_p', 'lat_i', 'lat_d', 'max_tilt', 'max_torque', 'max_z_acc', 'i_limit_att', 'i_limit_z', 'i_limit_xy')
SNAP_FIELDS: dict = {'time': (0, 1), 'pos': (1, 3), 'quat': (4, 4), 'omega': (8, 3), 'theta': (11, 2), 'phi': (13, 2), 'T_case': (15, 2), 'current': (17, 2)}
SNAP_WIDTH: int = 19
STATE_LAYOUT: dict = {'pos': (0, 3), 'quat': (3, 4), 'vel': (7, 3), 'omega': (10, 3), 'theta': (13, 2), 'phi': (15, 2), 'theta_dot': (17, 2), 'phi_dot': (19, 2), 'T_w': (21, 2), 'T_c': (23, 2), 'omega_eff': (25, 2), 'drive_phase': (27, 2), 'heave': (29, 2), 'heave_dot': (31, 2)}
STATE_UNITS: dict = {'pos': ('m', 'world position of the body-frame origin'), 'quat': ('-', 'attitude quaternion w, x, y, z (body -> world)'), 'vel': ('m/s', 'velocity of the origin in body coordinates'), 'omega': ('rad/s', 'angular velocity in body coordinates'), 'theta': ('rad', 'flap angle L, R'), 'phi': ('rad', 'pitch angle L, R'), 'theta_dot': ('rad/s', 'flap rate L, R'), 'phi_dot': ('rad/s', 'pitch rate L, R'), 'T_w': ('degC', 'winding temperature L, R'), 'T_c': ('degC', 'case temperature L, R'), 'omega_eff': ('rpm', 'filtered |thetadot| (effective speed) L, R'), 'drive_phase': ('rad', 'drive oscillator phase L, R'), 'heave': ('m', 'vertical wing heave (stroke_plane_compliance) L, R'), 'heave_dot': ('m/s', 'vertical wing heave rate L, R')}
