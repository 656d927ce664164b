"""Pure math of thrust_estimator: numpy only, no rclpy, no message packages, no rosbags, no yaml.

The core is kept flat (one module per concern, the plant a subpackage) rather than grouped into
folders: every module is small and named for what it computes, imports stay short and stable for
users' own code, and the index below says where each equation of docs/MODEL.md lives.  Each
equation is coded once, at the place named here; everything else calls it (inline copies in the
plant's hot loop are held against these by test/core/plant/test_rhs.py).

Equation -> its one home (MODEL.md numbering; S1..S13 are the speed aid's (:mod:`speed_aid`), docs/MODEL.md):

=========  =====================================================================================
M1         :func:`propeller.advance_ratio`; per sample :func:`propeller.advance_ratio_of`
M2, M3     :meth:`propeller.OpenWaterCurve.kt_at` / ``kq_at``;
           :meth:`propeller.OpenWaterPropeller.thrust_torque`
M4         :meth:`propeller.OpenWaterCurve.efficiency`
M5         :func:`vessel.advance_speed`
M6         :func:`four_quadrant.advance_angle`
M7, M8     :meth:`four_quadrant.FourQuadrantPropeller.thrust_torque`
M9         :meth:`four_quadrant.FourQuadrantPropeller.ct` / ``cq``; :func:`four_quadrant.fit_fourier`
M10        :func:`four_quadrant.m10_k_per_c`, :func:`four_quadrant.m10_c_per_k`,
           :func:`four_quadrant.m10_beta`; the uncovered beta arcs: :mod:`beta_arcs`
M11        :meth:`shaft.Shaft.acceleration`
M12        :meth:`shaft.Friction.torque`
M13        :func:`identification.identify_friction` (and the open-water identification there)
M14        :func:`vessel.surge_acceleration`
M15        :func:`vessel.axial_flow_rate`; steady state :func:`vessel.steady_axial_flow`
M16        :func:`propeller.quadratic_model` (:class:`propeller.LinearThrustModel`,
           :class:`axial_flow.PropellerModel`); fits :func:`propeller.fit_linear`
M17, M18   :meth:`observer.Observer.step`; gains and Proposition 1: :func:`observer.check_gains`
M19        :meth:`thrust_map.CurveMap.kq_hat`
M20        :meth:`thrust_map.CurveMap.invert` (zones, blend)
M21        :meth:`propeller.OpenWaterCurve.gqt`; bounded: :meth:`thrust_map.CurveMap.gqt_bounded`
M22        :meth:`thrust_map.CurveMap.evaluate` (:meth:`thrust_map.ThrustMap.evaluate`)
M23        :func:`thrust_map.advance_speed_estimate`
000 Th. 1  :class:`axial_flow.AxialFlowObserver`
000 Th. 2  :class:`controller.Controller` (parameters: :mod:`controller_params`),
           reference maps :func:`controller.thrust_to_speed`, :func:`controller.conventional_speed`
000 App. A :class:`motor.DCMotor`, :func:`motor.speed_loop_step`
=========  =====================================================================================

Other modules: :mod:`errors` (the domain errors), :mod:`validation` (checks, ``param()`` field
metadata: the one source of each parameter's description and range, ``build_section``,
``deep_merge``), :mod:`input_policy` (stamp rules shared by the estimator and controller),
:mod:`estimator` (the 001 scheme put together, with the C_T and static baselines),
:mod:`surge` (the measured surge speed: its wake and freshness),
:mod:`staleness` (how long ago an event was seen),
:mod:`profiles`, :mod:`losses`, :mod:`plant` (the simulated plant), :mod:`series` (propellers by
name: B-series tables, four-quadrant sets of :mod:`wageningen_4q`, the M16 fit of a series),
:mod:`bollard` (K_T0, K_Q0 from bollard runs).

Submodules are imported on demand (``from thrust_estimator.core import shaft``).
"""

from thrust_estimator.core.errors import InputError, ParameterError, ThrustEstimatorError

__all__ = ["InputError", "ParameterError", "ThrustEstimatorError"]
