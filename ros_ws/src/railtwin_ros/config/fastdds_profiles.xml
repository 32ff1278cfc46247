<?xml version="1.0" encoding="UTF-8"?>
<!--
  railtwin's Fast DDS defaults (scripts/env.sh points FASTRTPS_DEFAULT_PROFILES_FILE here unless
  it is set already). Block streams are RELIABLE KEEP_ALL (railtwin_ros/qos.py): a writer keeps
  each message until every subscriber has it, and a subscriber keeps it until the node takes it.
  Fast DDS's own limit is 5000 messages per endpoint, which let a lagging subscriber grow the
  twin's and the replay's memory by up to 12.5 MB per topic before back-pressure began (the
  soak test: sim_node +12 % over five loops). 1000 messages are 10 s of 0.1 s blocks at 10x;
  beyond that the publisher waits (railtwin_ros/backpressure.py). Every KEEP_LAST depth of the
  project stays below it.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <data_writer profile_name="railtwin_default_writer" is_default_profile="true">
      <topic>
        <resourceLimitsQos>
          <max_samples>1000</max_samples>
          <max_samples_per_instance>1000</max_samples_per_instance>
          <allocated_samples>100</allocated_samples>
        </resourceLimitsQos>
      </topic>
    </data_writer>
    <data_reader profile_name="railtwin_default_reader" is_default_profile="true">
      <topic>
        <resourceLimitsQos>
          <max_samples>1000</max_samples>
          <max_samples_per_instance>1000</max_samples_per_instance>
          <allocated_samples>100</allocated_samples>
        </resourceLimitsQos>
      </topic>
    </data_reader>
  </profiles>
</dds>
