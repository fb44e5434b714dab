<?xml version="1.0" encoding="UTF-8" ?>
<!--
  trustfly QoS profiles: the single place where transports and QoS are set. Code refers to them by
  name (common/dds/include/trustfly/dds/topics.hpp): a participant profile for the network mode, and
  per topic intent a "<intent>_writer" / "<intent>_reader" pair.

  Participants (chosen by trustfly::dds::Participant, see common/dds/README.md):
    trustfly_localhost  (default) DDS stays on this machine: built-in transports off, shared memory
                        (data sharing keeps working) + UDPv4 limited to 127.0.0.1, unicast initial
                        peers on 127.0.0.1 (probing 32 participant ports, so no multicast is needed
                        and every domain id works).
    trustfly_multihost  opt-in (TRUSTFLY_DDS_NETWORK=multihost, set by a launch file): built-in UDP
                        with multicast discovery on every interface, plus shared memory.
    trustfly_bench_shm / trustfly_bench_udp   single-transport participants for the data-plane
                        benchmark's "SHM copy" and "UDP loopback" modes (both localhost-only).
  DDS Security (docs/security.md) is not a profile: TRUSTFLY_DDS_SECURITY_DIR makes the participant
  factory add the dds.sec.* properties to whichever profile is chosen; the transports stay these.

  Intents (timing fitted to the 20 Hz planning loop; deadlines are wall-clock, so they are generous
  enough for lockstep runs slower than real time and only reported, never enforced):
    state_stream    VehicleState 100 Hz, TrustState 20 Hz: reliable, keep last 32 (a lockstep sim
                    sends 5 states per cycle back to back; a reader that falls behind under load
                    must not lose a cycle-tick state), deadline 100 ms.
    command         OperatorInput 20 Hz, Trajectory 20 Hz: reliable, keep last 4, deadline 500 ms.
    status          PlannerStatus, CollisionEvent: reliable, keep last 16.
    latched         ForestWorld: reliable, transient local, keep last 1 (late joiners get it).
    bulk_zero_copy  LocalEsdf 2 MiB, PointCloud 384 KiB: plain types over data sharing (loans),
                    reliable, keep last 2, deadline 500 ms.
    ros2_default    ROS-facing streams (/clock, /tf, odom, cmd_vel, display topics): the rclcpp
                    default (reliable, keep last 10, volatile); reliable writers also match
                    best-effort readers such as RViz2 sensor displays.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>trustfly_shm</transport_id>
        <type>SHM</type>
        <segment_size>8388608</segment_size>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>trustfly_udp_loopback</transport_id>
        <type>UDPv4</type>
        <maxInitialPeersRange>32</maxInitialPeersRange>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>trustfly_bench_shm_large</transport_id>
        <type>SHM</type>
        <segment_size>33554432</segment_size>
        <maxMessageSize>16777216</maxMessageSize>
      </transport_descriptor>
    </transport_descriptors>

    <!-- The default. Listens on UDPv4 127.0.0.1 only (metatraffic and user unicast locators;
         port 0 = the well-known ports of the participant id), so trustfly's own services reach
         each other over loopback UDP and never through a shared-memory port listener: Fast DDS
         2.9's SHM listeners could spin or lose a peer killed with -9 and restarted
         (docs/reliability.md, "Shared memory and restarts"). The SHM transport stays for output:
         participants left at vendor defaults (a ROS 2 tool on the host) announce SHM locators
         and an outside address the loopback white list cannot reach. The bulk topics (clouds,
         ESDF) are zero-copy through data sharing, which needs no transport. -->
    <participant profile_name="trustfly_localhost" is_default_profile="true">
      <rtps>
        <name>trustfly</name>
        <defaultUnicastLocatorList>
          <locator>
            <udpv4>
              <address>127.0.0.1</address>
            </udpv4>
          </locator>
        </defaultUnicastLocatorList>
        <builtin>
          <metatrafficUnicastLocatorList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </initialPeersList>
        </builtin>
        <userTransports>
          <transport_id>trustfly_shm</transport_id>
          <transport_id>trustfly_udp_loopback</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>

    <!-- Opt-in alternative to trustfly_localhost: also listens on shared memory, so small samples between
         trustfly's services go through SHM ports. ~9 % faster in the lockstep loop bench
         (real-time factor 4.37x against 3.99x, medians side by side) and ~0.4 ms lower
         state-to-trajectory p50, but a service restarted after kill -9 may not be rediscovered
         and a stopped peer's listener can spin (docs/reliability.md, "Shared memory and
         restarts"). Opt in with TRUSTFLY_DDS_PARTICIPANT_PROFILE=trustfly_localhost_shm. -->
    <participant profile_name="trustfly_localhost_shm">
      <rtps>
        <name>trustfly</name>
        <builtin>
          <initialPeersList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </initialPeersList>
        </builtin>
        <userTransports>
          <transport_id>trustfly_shm</transport_id>
          <transport_id>trustfly_udp_loopback</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>

    <participant profile_name="trustfly_multihost">
      <rtps>
        <name>trustfly</name>
        <userTransports>
          <transport_id>trustfly_shm</transport_id>
        </userTransports>
        <useBuiltinTransports>true</useBuiltinTransports>
      </rtps>
    </participant>

    <participant profile_name="trustfly_bench_shm">
      <rtps>
        <name>trustfly_bench_shm</name>
        <userTransports>
          <transport_id>trustfly_bench_shm_large</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>

    <participant profile_name="trustfly_bench_udp">
      <rtps>
        <name>trustfly_bench_udp</name>
        <builtin>
          <initialPeersList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </initialPeersList>
        </builtin>
        <userTransports>
          <transport_id>trustfly_udp_loopback</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>

    <!-- state_stream -->
    <data_writer profile_name="state_stream_writer">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <deadline><period><sec>0</sec><nanosec>100000000</nanosec></period></deadline>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>32</depth></historyQos></topic>
    </data_writer>
    <data_reader profile_name="state_stream_reader">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <deadline><period><sec>0</sec><nanosec>100000000</nanosec></period></deadline>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>32</depth></historyQos></topic>
    </data_reader>

    <!-- command -->
    <data_writer profile_name="command_writer">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <deadline><period><sec>0</sec><nanosec>500000000</nanosec></period></deadline>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>4</depth></historyQos></topic>
    </data_writer>
    <data_reader profile_name="command_reader">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <deadline><period><sec>0</sec><nanosec>500000000</nanosec></period></deadline>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>4</depth></historyQos></topic>
    </data_reader>

    <!-- status -->
    <data_writer profile_name="status_writer">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>16</depth></historyQos></topic>
    </data_writer>
    <data_reader profile_name="status_reader">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>16</depth></historyQos></topic>
    </data_reader>

    <!-- latched -->
    <data_writer profile_name="latched_writer">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
    </data_writer>
    <data_reader profile_name="latched_reader">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
    </data_reader>

    <!-- bulk_zero_copy: data sharing where the peer shares the host, a copying transport otherwise -->
    <data_writer profile_name="bulk_zero_copy_writer">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <deadline><period><sec>0</sec><nanosec>500000000</nanosec></period></deadline>
        <data_sharing><kind>AUTOMATIC</kind></data_sharing>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>2</depth></historyQos></topic>
      <historyMemoryPolicy>PREALLOCATED</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="bulk_zero_copy_reader">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <deadline><period><sec>0</sec><nanosec>500000000</nanosec></period></deadline>
        <data_sharing><kind>AUTOMATIC</kind></data_sharing>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>2</depth></historyQos></topic>
      <historyMemoryPolicy>PREALLOCATED</historyMemoryPolicy>
    </data_reader>

    <!-- bulk_copy: the benchmark's copying modes (data sharing off, same history) -->
    <data_writer profile_name="bulk_copy_writer">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>2</depth></historyQos></topic>
      <historyMemoryPolicy>PREALLOCATED</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="bulk_copy_reader">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>2</depth></historyQos></topic>
      <historyMemoryPolicy>PREALLOCATED</historyMemoryPolicy>
    </data_reader>

    <!-- ros2_default -->
    <data_writer profile_name="ros2_default_writer">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>10</depth></historyQos></topic>
    </data_writer>
    <data_reader profile_name="ros2_default_reader">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>10</depth></historyQos></topic>
    </data_reader>
  </profiles>
</dds>
