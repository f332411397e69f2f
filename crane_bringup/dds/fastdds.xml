<?xml version="1.0" encoding="UTF-8" ?>
<!--
  The Fast DDS participant profile crane-bringup gives the processes it starts (and the
  tests give their own), unless FASTRTPS_DEFAULT_PROFILES_FILE or
  FASTDDS_DEFAULT_PROFILES_FILE is set already or RMW_IMPLEMENTATION names another
  middleware. See docs/design.md, "The platform".

  Why: when five processes start at once on two cores, the participants created last
  missed the first ones' start-up announcements (Fast DDS's default: 5 at 100 ms, then one
  every 3 s), and the graph waited for the 3-s announcement: about 2 s of every launch's
  4.9 s to "graph connected". Announcing 12 times at 200 ms (2.4 s) covers a start-up on a
  loaded machine.

  And a participant that announces itself every second and is given up after 4 s without
  a word (Fast DDS's default: every 3 s, given up after 20 s). A process killed outright
  says nothing, and until its readers are given up every writer still sends to them and
  keeps their unacknowledged samples: the plant's step cost 1.6 ms of its CPU instead of
  0.9 ms, and the lockstep graph ran at 2.2-2.5x real time instead of 3.2x, for the 20 s after
  a stage was SIGKILLed. Four seconds still outlast a process stopped for a second
  (tests/test_bringup.py's stalled recorder) several times over.

  And every writer sends a heartbeat every 0.5 s (Fast DDS's default: 3 s). A reliable
  reader that missed samples (its shared-memory queue full while its process was stopped
  or starved) asks for them only when a heartbeat comes, and the control writers keep 1000
  samples, about 2.2 s of the lockstep ring: with a 3-s heartbeat they could be gone by
  then. A recorder stopped for 2 s lost 3 to 324 messages of a topic in each of 3 runs with
  the default, nothing in 4 runs with 0.5 s; the ring's speed and CPU were the same.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="crane_participant" is_default_profile="true">
    <rtps>
      <builtin>
        <discovery_config>
          <leaseDuration><sec>4</sec><nanosec>0</nanosec></leaseDuration>
          <leaseAnnouncement><sec>1</sec><nanosec>0</nanosec></leaseAnnouncement>
          <initialAnnouncements>
            <count>12</count>
            <period><sec>0</sec><nanosec>200000000</nanosec></period>
          </initialAnnouncements>
        </discovery_config>
      </builtin>
    </rtps>
  </participant>
  <data_writer profile_name="crane_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod><sec>0</sec><nanosec>500000000</nanosec></heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
