<!--
  The robot setup: controller and trajectory publisher against a real base (or any base
  that publishes odom and takes cmd_vel).

    ros2 launch diff_drive_tracking robot.launch.xml namespace:=robot1 cmd_vel_stamped:=true

  Arguments:
    namespace          the robot's namespace ('' for the root); topics and parameter files
                       (keyed /**/node) follow it
    use_sim_time       true when a /clock drives the run (Gazebo, a bag, a lockstep simulator)
    cmd_vel_stamped    true for ros2_control's diff_drive_controller on Jazzy (TwistStamped)
    lifecycle          true: the managed controller (lifecycle_controller), brought up by a
                       lifecycle manager (configure, activate); false: the plain node
    params_file        the controller's parameters
    trajectory_params_file  the trajectory publisher's parameters
-->
<launch>
  <arg name="namespace" default="" description="Namespace of the robot ('' for the root)"/>
  <arg name="use_sim_time" default="false" description="Follow /clock instead of the wall clock"/>
  <arg name="cmd_vel_stamped" default="false" description="Publish geometry_msgs/TwistStamped on cmd_vel"/>
  <arg name="lifecycle" default="false" description="Run the managed controller (lifecycle_controller)"/>
  <arg name="params_file" default="$(find-pkg-share diff_drive_tracking)/config/controller.yaml"
       description="Parameter file of the controller"/>
  <arg name="trajectory_params_file"
       default="$(find-pkg-share diff_drive_tracking)/config/trajectory_publisher.yaml"
       description="Parameter file of the trajectory publisher"/>

  <node pkg="diff_drive_tracking" exec="controller" name="controller"
        namespace="$(var namespace)" output="screen" unless="$(var lifecycle)">
    <param from="$(var params_file)"/>
    <param name="use_sim_time" value="$(var use_sim_time)"/>
    <param name="cmd_vel_stamped" value="$(var cmd_vel_stamped)"/>
  </node>
  <node pkg="diff_drive_tracking" exec="lifecycle_controller" name="controller"
        namespace="$(var namespace)" output="screen" if="$(var lifecycle)">
    <param from="$(var params_file)"/>
    <param name="use_sim_time" value="$(var use_sim_time)"/>
    <param name="cmd_vel_stamped" value="$(var cmd_vel_stamped)"/>
  </node>
  <node pkg="diff_drive_tracking" exec="trajectory_publisher" name="trajectory_publisher"
        namespace="$(var namespace)" output="screen">
    <param from="$(var trajectory_params_file)"/>
    <param name="use_sim_time" value="$(var use_sim_time)"/>
  </node>
</launch>
