<!--
  The simulated setup: the robot setup (controller, trajectory publisher) plus the kinematic
  simulator standing in for the base, all in real time, and optionally the recorder.

    ros2 launch diff_drive_tracking simulation.launch.xml namespace:=robot1 record:=true

  Arguments: those of robot.launch.xml, and
    simulator_params_file  the simulator's parameters (robot geometry, noise, scenario)
    record                 true: record the run's topics to a bag (the recorder node)
    recorder_params_file   the recorder's parameters (output directory, topics)
  The simulator and the controller must agree on cmd_vel_stamped; it is set on both.
-->
<launch>
  <arg name="namespace" default="" description="Namespace of the robot ('' for the root)"/>
  <arg name="use_sim_time" default="false" description="Follow /clock instead of the wall clock"/>
  <arg name="cmd_vel_stamped" default="false" description="TwistStamped on cmd_vel (both ends)"/>
  <arg name="lifecycle" default="false" description="Run the managed controller (lifecycle_controller)"/>
  <arg name="params_file" default="$(find-pkg-share diff_drive_tracking)/config/controller.yaml"
       description="Parameter file of the controller"/>
  <arg name="trajectory_params_file"
       default="$(find-pkg-share diff_drive_tracking)/config/trajectory_publisher.yaml"
       description="Parameter file of the trajectory publisher"/>
  <arg name="simulator_params_file"
       default="$(find-pkg-share diff_drive_tracking)/config/simulator.yaml"
       description="Parameter file of the simulator"/>
  <arg name="record" default="false" description="Record the run to a bag"/>
  <arg name="recorder_params_file"
       default="$(find-pkg-share diff_drive_tracking)/config/recorder.yaml"
       description="Parameter file of the recorder"/>

  <include file="$(find-pkg-share diff_drive_tracking)/launch/robot.launch.xml">
    <arg name="namespace" value="$(var namespace)"/>
    <arg name="use_sim_time" value="$(var use_sim_time)"/>
    <arg name="cmd_vel_stamped" value="$(var cmd_vel_stamped)"/>
    <arg name="lifecycle" value="$(var lifecycle)"/>
    <arg name="params_file" value="$(var params_file)"/>
    <arg name="trajectory_params_file" value="$(var trajectory_params_file)"/>
  </include>
  <node pkg="diff_drive_tracking" exec="simulator" name="simulator"
        namespace="$(var namespace)" output="screen">
    <param from="$(var simulator_params_file)"/>
    <param name="use_sim_time" value="$(var use_sim_time)"/>
    <param name="cmd_vel_stamped" value="$(var cmd_vel_stamped)"/>
  </node>
  <node pkg="diff_drive_tracking" exec="recorder" name="recorder"
        namespace="$(var namespace)" output="screen" if="$(var record)">
    <param from="$(var recorder_params_file)"/>
    <param name="use_sim_time" value="$(var use_sim_time)"/>
  </node>
</launch>
