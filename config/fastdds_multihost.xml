<?xml version="1.0" encoding="UTF-8" ?>
<!--
  lvs_ros: the Fast DDS profile of a graph spread over hosts (cameras and tracker on the robot's
  computer, the rest on a workstation; docs/multihost.md). UDPv4 only: no shared memory, so that
  no reader on another host (or in another network namespace of this host: test/graph/
  test_two_hosts.py) is offered a shared-memory locator it cannot use or should not use.

  This file names no address: which hosts are reached is set by the environment,
  ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST with ROS_STATIC_PEERS=<the other host's address>
  (unicast discovery to that host only) or ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET (multicast on
  every interface). To keep the traffic on one interface of a host with several, copy this file
  and add to the descriptor
      <interfaceWhiteList><address>THIS.HOST.ADDRESS</address><address>127.0.0.1</address></interfaceWhiteList>
  scripts/ros_env.sh and lvs_ros/process.py choose this file instead of fastdds_single_host.xml
  when FASTRTPS_DEFAULT_PROFILES_FILE is unset and the discovery range is not LOCALHOST or
  ROS_STATIC_PEERS is set.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>lvs_udp</transport_id>
      <type>UDPv4</type>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="lvs_multihost" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>lvs_udp</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
  <!--
    Endpoint memory: rmw_fastrtps gives every reader and writer PREALLOCATED_WITH_REALLOC history
    memory, whose sample buffers grow to the largest message seen and stay that size: after one
    4000x3000 image (36 MB) a reader keeps tens of MB for good. A process that sets
    RMW_FASTRTPS_USE_QOS_FROM_XML=1 takes these two profiles instead (blob_tracker does, for its
    image readers): readers DYNAMIC (a buffer per sample, freed when taken), writers as rmw's
    default. Other processes ignore them.
  -->
  <data_reader profile_name="lvs_reader" is_default_profile="true">
    <historyMemoryPolicy>DYNAMIC</historyMemoryPolicy>
  </data_reader>
  <data_writer profile_name="lvs_writer" is_default_profile="true">
    <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
  </data_writer>
</profiles>
