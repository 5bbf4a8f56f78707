<?xml version="1.0" encoding="UTF-8"?>
<!--
  The Fast DDS profile every node of auv_formation uses unless FASTRTPS_DEFAULT_PROFILES_FILE
  or FASTDDS_DEFAULT_PROFILES_FILE names one of the user's own (auv_formation/ros/dds_profile.py;
  docs/ros.md, "DDS profile").

  One change from Fast DDS's defaults: a reliable writer sends its heartbeat every 50 ms, not
  every 3 s. Every topic of the graph is reliable, and a reliable reader delivers in order: once
  one sample to it is lost (a plant stopped for 3 s by SIGSTOP lost one on its shared-memory
  port), every later wrench waits until the writer's next heartbeat lets the gap be repaired.
  With the 3 s default a free-running plant received 150 steps of wrenches in one burst 1.5 s
  late and its loop ran open until a barrier was crossed; with 50 ms the worst input seen was
  18 ms late.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <data_writer profile_name="auv_formation_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod>
        <sec>0</sec>
        <nanosec>50000000</nanosec>
      </heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
