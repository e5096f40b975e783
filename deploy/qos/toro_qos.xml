<?xml version="1.0" encoding="UTF-8"?>
<!--
  toro-standup QoS profiles (Fast DDS 2.9). Loaded through FASTRTPS_DEFAULT_PROFILES_FILE (the deploy
  launcher sets it) or explicitly by common/dds (toro::dds::loadProfiles).

  Discovery: SIMPLE discovery with unicast initial peers on loopback only, so that it works on machines
  without multicast (CI's loopback has no MULTICAST flag). Every participant announces itself to the
  well-known unicast metatraffic ports of participant ids 0..31 on 127.0.0.1. To run across machines, add
  the other hosts to initialPeersList (or switch to fast-discovery-server) and widen the whitelist.
  Data: UDPv4 on loopback only, no shared-memory transport. The services run their tick inside the
  receive thread's on_data_available (common/dds Notifier::runInPlace: one thread wake-up per sample instead
  of two), and Fast DDS 2.9.1's SHM transport does not survive a listener killed while it processes a
  buffer: the port's watchdog checks only listeners that are waiting, so a surviving writer keeps pushing
  into the dead process's orphaned port segment and the restarted process never gets its data (fixed in
  Fast DDS 2.11.1, eProsima/Fast-DDS#3639). A killed UDP socket leaves nothing behind. Measured (test/bench/
  PROFILE.md): UDP costs the same CPU as SHM with the woken loop, and UDP with the tick in place is cheaper
  than SHM with the woken loop. No files in /dev/shm either. Data-sharing is OFF on every endpoint (with
  KEEP_LAST 1 it was seen to drop samples in 2.9.1; with deeper histories it was slower).

  Liveliness: no endpoint lease on the 1 kHz topics (the default, AUTOMATIC with an infinite lease). A
  finite lease made every received sample re-arm a liveliness timer, waking the event thread once more per
  sample (-11 to -19 % CPU per tick without it, test/bench/PROFILE.md); AUTOMATIC liveliness only says the
  writer's participant is alive, which the participant lease (2 s) already says, and the deadline says
  sooner that a writer went silent.

  Deadlines: Fast DDS 2.9.1 rounds its deadline timer to whole milliseconds and fires false misses below
  about 3-5 ms at 1 kHz, so realtime topics use 10 ms and rely on an application watchdog on the header tick
  for faster reactions.

  Lockstep's periodic topics are BEST_EFFORT and have no DDS deadline. The lockstep protocol is its own
  reliability: the bridge re-publishes the waiting tick's RobotState every 100 ms, and every stage answers
  a re-sent tick again, so a lost sample costs 100 ms of wall time and nothing else; RELIABLE only added
  heartbeats, acknowledgements and their timers. The deadline there was a liveness bound (1 s: in lockstep a
  tick can legitimately take long when a process is slow or being debugged). common/dds checks that bound
  in the application (dds::livenessBound: the same deadline-missed counts and events), because Fast DDS
  re-arms a deadline timer on every sample sent or received and wakes its event thread for it. Together,
  interleaved (test/bench/PROFILE.md): 38 -> 9 thread wake-ups and ~1400 -> ~940 us of CPU per tick.
  Realtime's periodic topics are BEST_EFFORT too, with the 10 ms DDS deadline (the production supervision,
  with the 3-tick watchdog on header ticks): at 1 kHz a lost sample is superseded by the next one a
  millisecond later, before a retransmission could arrive, and RELIABLE's heartbeats, acknowledgements
  and per-sample timers cost the realtime chain ~20 % of its CPU (60 s standing, pinned FIFO: 950-1030
  -> 778-824 us per tick of all processes; arrival p99 645-693 -> 595-631 us; test/bench/PROFILE.md).
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <!-- Every interface of the machine: the robot link. On a computer with more networks, list the link's
           address here (<interfaceWhiteList><address>...</address></interfaceWhiteList>). -->
      <transport_descriptor>
        <transport_id>toro_udp_net</transport_id>
        <type>UDPv4</type>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>toro_udp_loopback</transport_id>
        <type>UDPv4</type>
        <maxInitialPeersRange>32</maxInitialPeersRange>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="toro_participant" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>toro_udp_loopback</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <discoveryProtocol>SIMPLE</discoveryProtocol>
            <!-- A killed process is noticed within 2 s (default lease is 20 s). -->
            <leaseDuration><sec>2</sec></leaseDuration>
            <leaseAnnouncement><sec>0</sec><nanosec>500000000</nanosec></leaseAnnouncement>
            <initialAnnouncements>
              <count>10</count>
              <period><sec>0</sec><nanosec>50000000</nanosec></period>
            </initialAnnouncements>
          </discovery_config>
          <initialPeersList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>

    <!-- The stack across machines: discovery through a server (its address set by common/dds from
         TORO_DDS_DISCOVERY_SERVER, which also turns the participant into a CLIENT), UDPv4 only. -->
    <participant profile_name="toro_participant_net">
      <rtps>
        <userTransports>
          <transport_id>toro_udp_net</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <discoveryProtocol>CLIENT</discoveryProtocol>
            <!-- Ping the server every 100 ms until it answers (default 450 ms): a restarted process is
                 back within a few ticks of the server being reachable. -->
            <clientAnnouncementPeriod><sec>0</sec><nanosec>100000000</nanosec></clientAnnouncementPeriod>
            <leaseDuration><sec>2</sec></leaseDuration>
            <leaseAnnouncement><sec>0</sec><nanosec>500000000</nanosec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>

    <!-- 1 kHz control topics in realtime mode: best effort, the 10 ms DDS deadline (see the header). -->
    <data_writer profile_name="realtime.periodic">
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <deadline><period><sec>0</sec><nanosec>10000000</nanosec></period></deadline>
        <data_sharing><kind>OFF</kind></data_sharing>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>4</depth></historyQos></topic>
    </data_writer>
    <data_reader profile_name="realtime.periodic">
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <deadline><period><sec>0</sec><nanosec>10000000</nanosec></period></deadline>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>4</depth></historyQos></topic>
    </data_reader>

    <!-- 1 kHz control topics in lockstep mode: best effort, the 1 s liveness bound checked by common/dds
         (see the header). -->
    <data_writer profile_name="lockstep.periodic">
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>8</depth></historyQos></topic>
    </data_writer>
    <data_reader profile_name="lockstep.periodic">
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>8</depth></historyQos></topic>
    </data_reader>

    <!-- Per-process health at 10 Hz, both modes. -->
    <data_writer profile_name="health">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <deadline><period><sec>1</sec></period></deadline>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>4</depth></historyQos></topic>
    </data_writer>
    <data_reader profile_name="health">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <deadline><period><sec>1</sec></period></deadline>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>16</depth></historyQos></topic>
    </data_reader>

    <!-- Operator requests: aperiodic and reliable; VOLATILE so that a restarted process never replays an old
         request (a stale OP_SAFE_MODE or OP_REARM). Senders wait for a match before writing. -->
    <data_writer profile_name="operator">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>8</depth></historyQos></topic>
    </data_writer>
    <data_reader profile_name="operator">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>8</depth></historyQos></topic>
    </data_reader>
  </profiles>
</dds>
