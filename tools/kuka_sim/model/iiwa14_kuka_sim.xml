<!-- iiwa14 plant for soft-contact tests. Kinematics/inertias/collision spheres from
     google-deepmind/mujoco_menagerie kuka_iiwa_14/iiwa14.xml (BSD-3-Clause, derived from Drake).
     Meshes (visual) dropped, position servos replaced by torque motors, tool + tissue added. -->
<!-- kuka_sim plant (tools/kuka_sim/plant.cpp), derived from ../shared/data/iiwa14/iiwa14_soft_contact.xml.
     Changes against that file:
     - MuJoCo's own contact is disabled (<flag contact="disable"/>, no <pair>): the plant computes
       the tip/pad distance itself (sphere against the top face of the pad box) and applies an
       explicit Hertz + Hunt-Crossley + bristle-friction law through xfrc_applied.
     - The pad's position servo is replaced by a force motor ("lift_motor"): the plant closes its
       own PD loop with gravity and acceleration feed-forward, so the pulse is set per run.
     - The slide has no passive damping (it only lagged the pulse) and a wider travel (+-30 mm).
     - Motors have no ctrlrange: the plant clamps to config::robot tau_max itself.
     - Sensors: force/torque at the "ft" site (flange/tool interface) only.
     Geometry and masses of the arm, tool and pad are unchanged (the plant checks tip radius,
     tool mass and pad top against config/robot.hpp and contact.hpp at load). -->
<mujoco model="iiwa14_kuka_sim">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="Euler" cone="elliptic" solver="Newton"
          iterations="50" tolerance="1e-10">
    <flag contact="disable"/>
  </option>
  <size njmax="200" nconmax="50"/>
  <default>
    <default class="iiwa">
      <joint axis="0 0 1" armature="0.05" damping="0.1"/>
      <geom type="sphere" contype="0" conaffinity="0" group="3"/>
      <default class="joint1"><joint range="-2.96706 2.96706"/>
        <default class="joint2"><joint range="-2.0944 2.0944"/></default>
      </default>
      <default class="joint3"><joint range="-3.05433 3.05433"/></default>
    </default>
  </default>
  <worldbody>
    <geom name="floor" type="plane" size="2 2 0.1" contype="0" conaffinity="0"/>
    <body name="base" childclass="iiwa">
      <inertial mass="5" pos="-0.1 0 0.07" diaginertia="0.05 0.06 0.03"/>
      <geom size="0.12" pos="0 0 0.03"/>
      <body name="link1" pos="0 0 0.1575">
        <inertial mass="5.76" pos="0 -0.03 0.12" diaginertia="0.0333 0.033 0.0123"/>
        <joint name="joint1" class="joint1"/>
        <geom size="0.08"/>
        <body name="link2" pos="0 0 0.2025" quat="0 0 1 1">
          <inertial mass="6.35" pos="0.0003 0.059 0.042" diaginertia="0.0305 0.0304 0.011" quat="0 0 1 1"/>
          <joint name="joint2" class="joint2"/>
          <geom size="0.095" pos="0 0 -0.01"/>
          <body name="link3" pos="0 0.2045 0" quat="0 0 1 1">
            <inertial mass="3.5" pos="0 0.03 0.13" diaginertia="0.025 0.0238 0.0076"/>
            <joint name="joint3" class="joint1"/>
            <geom size="0.075" pos="0 0 0.0355"/>
            <body name="link4" pos="0 0 0.2155" quat="1 1 0 0">
              <inertial mass="3.5" pos="0 0.067 0.034" diaginertia="0.017 0.0164 0.006" quat="1 1 0 0"/>
              <joint name="joint4" class="joint2"/>
              <geom size="0.078" pos="0 0.01 0.046"/>
              <body name="link5" pos="0 0.1845 0" quat="0 0 1 1">
                <inertial mass="3.5" pos="0.0001 0.021 0.076" diaginertia="0.01 0.0087 0.00449"/>
                <joint name="joint5" class="joint1"/>
                <geom size="0.075" pos="0 0 0.0335"/>
                <body name="link6" pos="0 0 0.2155" quat="1 1 0 0">
                  <inertial mass="1.8" pos="0 0.0006 0.0004" diaginertia="0.0049 0.0047 0.0036" quat="1 1 0 0"/>
                  <joint name="joint6" class="joint2"/>
                  <geom size="0.08"/>
                  <body name="link7" pos="0 0.081 0" quat="0 0 1 1">
                    <inertial mass="1.2" pos="0 0 0.02" diaginertia="0.001 0.001 0.001"/>
                    <joint name="joint7" class="joint3"/>
                    <geom size="0.06" pos="0 0 0.001"/>
                    <site name="flange" pos="0 0 0.045"/>
                    <!-- tool: own body so a force/torque sensor sits between flange and tool -->
                    <body name="tool" pos="0 0 0.045">
                      <inertial mass="0.2" pos="0 0 0.05" diaginertia="2e-4 2e-4 5e-5"/>
                      <site name="ft" pos="0 0 0"/>
                      <geom name="shaft" type="capsule" fromto="0 0 0 0 0 0.085" size="0.008"/>
                      <geom name="tip" type="sphere" pos="0 0 0.1" size="0.015"
                            contype="0" conaffinity="0" group="1"/>
                      <site name="tipc" pos="0 0 0.1"/>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
    <!-- silicone pad on a slide along its normal; the plant servoes it (pulse, offset, tilt) -->
    <body name="platform" pos="0.55 0 0.09">
      <joint name="lift" type="slide" axis="0 0 1" range="-0.03 0.03"/>
      <inertial mass="1.0" pos="0 0 0" diaginertia="0.004 0.004 0.007"/>
      <geom name="tissue" type="box" size="0.12 0.12 0.02" pos="0 0 0" contype="0" conaffinity="0" rgba="1 .8 .7 1"/>
    </body>
  </worldbody>
  <actuator>
    <motor name="m1" joint="joint1"/>
    <motor name="m2" joint="joint2"/>
    <motor name="m3" joint="joint3"/>
    <motor name="m4" joint="joint4"/>
    <motor name="m5" joint="joint5"/>
    <motor name="m6" joint="joint6"/>
    <motor name="m7" joint="joint7"/>
    <motor name="lift_motor" joint="lift"/>
  </actuator>
  <sensor>
    <force name="ft_force" site="ft"/>
    <torque name="ft_torque" site="ft"/>
  </sensor>
</mujoco>
