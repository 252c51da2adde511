<?xml version="1.0" encoding="UTF-8" ?>
<!--
  lvs_ros: the Fast DDS profile of a graph on one host (lvs launch sim, lvs demo, the tests).
  scripts/ros_env.sh and lvs_ros/process.py point FASTRTPS_DEFAULT_PROFILES_FILE here unless the
  user set it (set it, even to the empty string, to keep Fast DDS's own defaults or your own file).

  Shared memory with a 16 MiB segment, and UDPv4 on 127.0.0.1 only; Fast DDS's builtin
  transports (UDPv4 on every interface + SHM with a 512 KiB segment) are off.

  Segment size. A 640x480 rgb8 image is 640 * 480 * 3 = 921,600 bytes of data (plus < 1 KB of
  header and CDR framing): 1,843,200 bytes for the stereo pair, more than three times Fast DDS's
  default 512 KiB segment, so with the defaults every image goes over UDP in 64 KB fragments and
  frames are lost (docs/bench.md section 2). All writers of one participant (process) share its
  segment. stereo_camera's two image writers keep up to KEEP_LAST 2 (common.IMAGE_QOS) samples
  each until every reader has taken them, plus the one being written: up to 6 images, 5.5 MB, in
  the segment at once. 16 MiB = 16,777,216 bytes holds that three times over (slack for the
  segment's allocator and for a reader that lags a frame), i.e. 9 stereo pairs; it is the size
  docs/bench.md measured (0 of 1800 frames lost at 640x480, 60 Hz). /dev/shm pages are used only
  as they are written.

  Nothing here names an address other than 127.0.0.1. Discovery stays where
  ROS_AUTOMATIC_DISCOVERY_RANGE (LOCALHOST by default in ros_env.sh) puts it. For a graph spread
  over several hosts use fastdds_multihost.xml instead (docs/multihost.md).
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>lvs_shm</transport_id>
      <type>SHM</type>
      <segment_size>16777216</segment_size>
    </transport_descriptor>
    <transport_descriptor>
      <transport_id>lvs_udp_loopback</transport_id>
      <type>UDPv4</type>
      <interfaceWhiteList><address>127.0.0.1</address></interfaceWhiteList>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="lvs_single_host" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>lvs_shm</transport_id>
        <transport_id>lvs_udp_loopback</transport_id>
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
