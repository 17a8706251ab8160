<?xml version="1.0" encoding="UTF-8" ?>
<!-- drill_twin's default Fast DDS profile (loaded through FASTRTPS_DEFAULT_PROFILES_FILE unless the user
     sets their own; see drill_twin/dds.py). ROS QoS (history, depth, reliability, durability) still comes
     from the nodes; this file sets only what ROS QoS cannot:
     - heartbeatPeriod 50 ms (Fast DDS default: 3 s): readers acknowledge on heartbeats, so a node's final
       wait for its reliable subscribers' acknowledgements takes ~50 ms instead of seconds;
     - no sample limits on keep-all histories (Fast DDS default: 5000 per writer, after which publish
       blocks and then fails): a lockstep writer keeps every sample a stalled subscriber has not yet
       acknowledged, and frees it on acknowledgement. -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <data_writer profile_name="drill_twin_writer" is_default_profile="true">
    <topic>
      <resourceLimitsQos>
        <max_samples>-1</max_samples>
        <max_instances>-1</max_instances>
        <max_samples_per_instance>-1</max_samples_per_instance>
        <allocated_samples>100</allocated_samples>
      </resourceLimitsQos>
    </topic>
    <times>
      <heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod>
    </times>
    <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
  </data_writer>
  <data_reader profile_name="drill_twin_reader" is_default_profile="true">
    <topic>
      <resourceLimitsQos>
        <max_samples>-1</max_samples>
        <max_instances>-1</max_instances>
        <max_samples_per_instance>-1</max_samples_per_instance>
        <allocated_samples>100</allocated_samples>
      </resourceLimitsQos>
    </topic>
    <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
  </data_reader>
</profiles>
