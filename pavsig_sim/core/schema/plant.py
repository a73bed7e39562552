"""The simulated rig's sections: workspace, arm, sensors and loop timing."""

from __future__ import annotations

from dataclasses import dataclass

from pavsig_sim.core.schema.leaf import _f


@dataclass(frozen=True)
class WorkspaceConfig:
    """The square, conductive-walled workspace, seen from above; the shoulder axis at (0, 0),
    the arm pointing along +y at the shoulder's centre position. The side walls run from
    y = depth_m - width_m to the back wall at y = depth_m (a square of side width_m). The
    paper gives no dimensions; these are estimates that put the left/right contacts at about
    28 deg from centre with the default arm (see pavsig_sim.plant.geometry)."""

    width_m: float = _f(
        0.43,
        "distance between the left and right contact walls (m). The paper does not give it; "
        "0.43 m puts the walls at +/-31 deg of shoulder rotation, inside shoulder bins 10 and "
        "21 rather than on a bin edge",
        min=0.0,
        min_open=True,
        unit="m",
        compiled="setup",
    )
    depth_m: float = _f(
        0.60,
        "distance from the shoulder axis to the back wall (m; estimate)",
        min=0.0,
        min_open=True,
        unit="m",
        compiled="setup",
    )
    center_x_m: float = _f(
        0.0,
        "lateral offset of the workspace centre from the shoulder axis (m)",
        unit="m",
        compiled="setup",
    )
    wall_friction: float = _f(
        0.3,
        "rod-on-wall friction coefficient (conductive tape on wood; estimate)",
        min=0.0,
        unit="",
        compiled="read",
    )


@dataclass(frozen=True)
class PlantConfig:
    """The pymunk model of the Bento Arm: geometry, servos, play, inertia.

    Lengths are horizontal projections from the SolidWorks model as encoded in brachI/Oplexus
    (BentoArm_Utilities/inverse_kinematics.py, cm): shoulder axis to elbow axis 2.9; elbow to
    wrist rotator 15.12, to wrist flexor 4.38, to hand mount 8.43. The hand is replaced by the
    rod (length and radius estimated). Masses are estimates from the servo datasheets (MX-106
    153 g, MX-28 72 g) plus printed parts. The real elbow flexes in a vertical plane; this
    top-down model folds it into the plane (it is held still in the task)."""

    physics_dt_s: float = _f(
        0.001, "fixed physics step (s)", min=0.0, min_open=True, max=0.01, unit="s", compiled="read"
    )
    solver_iterations: int = _f(
        6,
        "pymunk constraint-solver iterations per step (accuracy vs "
        "speed; 6 keeps the play stops within 1 % of the configured play)",
        min=1,
        max=100,
        unit="",
        compiled="setup",
    )
    backlash_deg: float = _f(
        0.33,
        "shoulder gear play (deg; MX-64 backlash 20 arcmin)",
        min=0.0,
        unit="deg",
        compiled="setup",
    )
    elbow_backlash_deg: float = _f(
        0.33,
        "elbow gear play (deg; MX-106 backlash 20 arcmin)",
        min=0.0,
        unit="deg",
        compiled="setup",
    )
    upper_arm_length_m: float = _f(
        0.029,
        "shoulder axis to elbow axis, seen from above (m; SolidWorks via brachI/Oplexus IK)",
        min=0.0,
        min_open=True,
        unit="m",
        compiled="setup",
    )
    forearm_length_m: float = _f(
        0.379,
        "elbow axis to rod tip, rod included (m; 0.279 to the hand mount from SolidWorks + rod)",
        min=0.0,
        min_open=True,
        unit="m",
        compiled="setup",
    )
    rod_length_m: float = _f(
        0.10,
        "the conductive rod that replaces the hand (m; estimate)",
        min=0.0,
        min_open=True,
        unit="m",
        compiled="setup",
    )
    rod_radius_m: float = _f(
        0.006,
        "rod radius incl. conductive tape (m; estimate)",
        min=0.0,
        min_open=True,
        unit="m",
        compiled="setup",
    )
    upper_arm_mass_kg: float = _f(
        0.30,
        "upper arm link incl. elbow servo (kg; MX-106 153 g + brackets, estimate)",
        min=0.0,
        min_open=True,
        unit="kg",
        compiled="setup",
    )
    forearm_mass_kg: float = _f(
        0.40,
        "forearm + wrist servos + rod (kg; 2 x MX-28 72 g + tube, shells, rod, estimate)",
        min=0.0,
        min_open=True,
        unit="kg",
        compiled="setup",
    )
    rotor_inertia_kgm2: float = _f(
        3e-3,
        "reflected rotor inertia seen at the output (kg m^2; "
        "estimate: coreless rotor ~0.8 g cm^2 x 200^2 gear ratio)",
        min=0.0,
        min_open=True,
        unit="kg m^2",
        compiled="setup",
    )
    joint_damping_nms: float = _f(
        0.05,
        "viscous joint damping (N m s/rad; estimate)",
        min=0.0,
        unit="N m s/rad",
        compiled="setup",
    )
    joint_friction_nm: float = _f(
        0.05, "Coulomb joint friction (N m; estimate)", min=0.0, unit="N m", compiled="setup"
    )
    p_gain: int = _f(
        32,
        "Dynamixel MX P gain (control table default 32)",
        min=1,
        max=254,
        unit="",
        compiled="read",
    )
    shoulder_stall_torque_nm: float = _f(
        6.0, "MX-64 stall torque at 12 V (N m)", min=0.0, min_open=True, unit="N m", compiled="read"
    )
    shoulder_no_load_rpm: float = _f(
        63.0,
        "MX-64 no-load speed at 12 V (rpm)",
        min=0.0,
        min_open=True,
        unit="rpm",
        compiled="read",
    )
    elbow_stall_torque_nm: float = _f(
        8.4,
        "MX-106 stall torque at 12 V (N m)",
        min=0.0,
        min_open=True,
        unit="N m",
        compiled="read",
    )
    elbow_no_load_rpm: float = _f(
        45.0,
        "MX-106 no-load speed at 12 V (rpm)",
        min=0.0,
        min_open=True,
        unit="rpm",
        compiled="read",
    )
    torque_limit: float = _f(
        1.0,
        "torque limit as a fraction of stall torque",
        min=0.0,
        max=1.0,
        unit="",
        compiled="read",
    )
    shoulder_min_ticks: int = _f(
        1028,
        "shoulder software limit, left (ticks)",
        min=0,
        max=4095,
        unit="ticks",
        compiled="read",
    )
    shoulder_max_ticks: int = _f(
        3073,
        "shoulder software limit, right (ticks)",
        min=0,
        max=4095,
        unit="ticks",
        compiled="read",
    )
    elbow_min_ticks: int = _f(
        1784, "elbow software limit, lowest (ticks)", min=0, max=4095, unit="ticks", compiled="read"
    )
    elbow_max_ticks: int = _f(
        2570,
        "elbow software limit, highest (ticks)",
        min=0,
        max=4095,
        unit="ticks",
        compiled="read",
    )
    shoulder_speed_cap_units: int = _f(
        67,
        "shoulder moving-speed cap (speed units)",
        min=1,
        max=1023,
        unit="speed units",
        compiled="read",
    )
    elbow_speed_cap_units: int = _f(
        45,
        "elbow moving-speed cap (speed units)",
        min=1,
        max=1023,
        unit="speed units",
        compiled="read",
    )
    shoulder_start_ticks: int = _f(
        2048,
        "shoulder position at t = 0 (ticks; 2048 = straight ahead)",
        min=0,
        max=4095,
        unit="ticks",
        compiled="setup",
    )
    elbow_start_ticks: int = _f(
        2048,
        "elbow position at t = 0 (ticks; 2048 = straight)",
        min=0,
        max=4095,
        unit="ticks",
        compiled="setup",
    )
    goal_horizon_s: float = _f(
        0.1,
        "velocity commands become goals this far ahead at the commanded speed (s)",
        min=0.0,
        min_open=True,
        unit="s",
        compiled="read",
    )
    motor_response_s: float = _f(
        0.001,
        "goal write to motor response (s): the SYNC_WRITE leaves through the USB-serial "
        "adapter in the next 1 ms USB frame, takes 0.2 ms on the 1 Mbps bus, and the MX "
        "applies it on its next control cycle. Estimate (no measurement): 0.5-3 ms",
        min=0.0,
        max=1.0,
        unit="s",
        compiled="read",
    )
    contact_compliance_m_per_n: float = _f(
        2e-4,
        "compliance of the contact (m/N; 0 = rigid): the taped rod, its 3D-printed mount and "
        "the taped wall in series, lumped where they touch. Estimate: 2e-4 (5 N/mm); a 12 mm "
        "wooden dowel alone is ~3e-5, a printed mount 1e-4..5e-4. At most 5e-4, so that even "
        "the stall push (15 N at the tip) sinks less than the rod's and wall's radii (11 mm)",
        min=0.0,
        max=5e-4,
        unit="m/N",
        compiled="read",
    )
    contact_damping_ratio: float = _f(
        1.0,
        "damping ratio of that compliance (tape, printed plastic and wood: no bounce; "
        "estimate 0.5-2)",
        min=0.0,
        unit="",
        compiled="read",
    )
    contact_mass_kg: float = _f(
        0.02,
        "moving mass of the compliant face (kg): the rod tip and tape; small next to the "
        "arm's 0.16 kg at the tip, so the arm's inertia sets the impact (estimate)",
        min=0.0,
        min_open=True,
        unit="kg",
        compiled="setup",
    )


@dataclass(frozen=True)
class SensorsConfig:
    """Encoders, bus and the contact ADC."""

    encoder_noise_ticks: float = _f(
        1.0, "sd of encoder read noise (ticks)", min=0.0, unit="ticks", compiled="setup"
    )
    bus_latency_s: float = _f(
        0.001,
        "servo bus read latency (s): a BULK_READ's status packets at 1 Mbps (~0.2 ms each) "
        "and the USB-serial adapter (FTDI latency timer 1 ms as ROBOTIS recommends; the "
        "factory 16 ms would not allow the measured 2-7 ms loop). Readings are this (plus "
        "sensors.return_delay_s) older than the read's return. Estimate: 0.5-2 ms",
        min=0.0,
        max=1.0,
        unit="s",
        compiled="read",
    )
    return_delay_s: float = _f(
        0.0005,
        "Dynamixel Return Delay Time (s): each servo waits this long before its status "
        "packet (MX control table address 5, 2 us per unit, factory 250 = 0.5 ms; ROBOTIS "
        "e-Manual). It lies between the servo's sample and the host's goal write",
        min=0.0,
        max=0.000508,
        unit="s",
        compiled="read",
    )
    contact_sample_period_s: float = _f(
        0.002,
        "Arduino contact sampling period (s): the sketch reads the wall channels every 2000 us "
        "(hardware_bridge/arduino/pavsig_contact/pavsig_contact.ino); the phase is drawn per "
        "trial",
        min=0.0,
        min_open=True,
        max=1.0,
        unit="s",
        compiled="read",
    )
    contact_transport_s: float = _f(
        0.001,
        "USB-serial line transport (s): the Leonardo's native USB CDC sends a line in the "
        "next 1 ms full-speed frame to the host driver. Estimate: 0.5-2 ms",
        min=0.0,
        max=1.0,
        unit="s",
        compiled="read",
    )
    contact_host_read_s: float = _f(
        0.001,
        "host serial read (s): from a line's arrival to its being the newest line the loop "
        "can take (brachI/Oplexus: a SerialPort DataReceived handler ReadLine()s it into "
        "RxString, which the loop parses at its start, before the servo bulk read). "
        "Estimate: 0.5-16 ms (Windows thread-pool dispatch)",
        min=0.0,
        max=1.0,
        unit="s",
        compiled="read",
    )
    stale_read_s: float = _f(
        0.0,
        "extra age of the readings the loop acts on (s): the servo sample (and the contact "
        "line taken with it) is this much older than the bus makes it, as when the host "
        "reads the servos on another thread and the loop uses the last snapshot. 0 = "
        "brachI/Oplexus, whose loop bulk-reads the servos itself each pass (mainForm.cs "
        "UpdateState); estimate for the study: 0-16 ms (one loop of 2-7 ms, or a Windows "
        "timer tick of 15.6 ms)",
        min=0.0,
        max=1.0,
        unit="s",
        compiled="setup",
    )
    adc_noise_counts: float = _f(
        3.0, "sd of contact ADC noise (counts)", min=0.0, unit="counts", compiled="setup"
    )
    adc_contact_counts: int = _f(
        1000,
        "ADC counts when the rod touches a wall (counts)",
        min=0,
        max=1023,
        unit="counts",
        compiled="read",
    )
    contact_threshold_adc: int = _f(
        300,
        "ADC counts above which a channel counts as contact",
        min=0,
        max=1023,
        unit="counts",
        compiled="read",
    )
    speed_noise_units: float = _f(
        2.0,
        "sd of present-speed read noise (speed units); MX servos estimate speed from "
        "encoder differences, so readings scatter by a few units (estimate)",
        min=0.0,
        unit="speed units",
        compiled="setup",
    )
    still_below_units: float = _f(
        2.0,
        "a joint turning slower than this (speed units, true speed) reads as a still MX: its "
        "position without read noise and exactly 0 speed. The Bento Arm's positions logged at "
        "rest through brachI/Oplexus (BentoArm_Utilities/*_dynavalues.csv, 2400 samples at "
        "10 ms of five MX servos) never flicker by a tick, and the MX derives its speed from "
        "the encoder; the e-Manual states no read noise. The threshold is an estimate (1-3 "
        "units): above the +/-1.5-unit jitter of a held link's simulated speed inside its "
        "play (0.05 ticks, which no encoder resolves); 0 = noise on every read",
        min=0.0,
        max=100.0,
        unit="speed units",
        compiled="read",
    )


@dataclass(frozen=True)
class TimingConfig:
    """The control loop's irregular period (2-7 ms per loop on the real arm)."""

    loop_period_s: float = _f(
        0.004,
        "mean control period (s)",
        min=0.0,
        min_open=True,
        max=1.0,
        unit="s",
        compiled="setup",
    )
    loop_jitter_s: float = _f(
        0.001, "sd of the period around its mean (s)", min=0.0, unit="s", compiled="setup"
    )
    loop_min_period_s: float = _f(
        0.002, "shortest period (s)", min=0.0, min_open=True, max=1.0, unit="s", compiled="setup"
    )
    stall_probability: float = _f(
        0.002, "chance that a loop stalls (per loop)", min=0.0, max=1.0, unit="", compiled="setup"
    )
    stall_s: float = _f(
        0.03,
        "mean extra length of a stalled loop (s, exponential)",
        min=0.0,
        max=1.0,
        unit="s",
        compiled="setup",
    )
    timer_granularity_s: float = _f(
        0.015625,
        "tick of the host OS's timer clock (s): a timer due at t fires at the first tick at "
        "or after t (the ticks' phase is drawn per trial). Windows' default timer resolution "
        "is 15.625 ms (64 Hz) unless a program calls timeBeginPeriod (then 1 ms); 0 = exact "
        "timers. Used by automotion.poll_period_s only (the control loop's period is "
        "measured, timing.loop_period_s). Range for the study: 0.001-0.015625",
        min=0.0,
        max=0.1,
        unit="s",
        compiled="read",
    )
