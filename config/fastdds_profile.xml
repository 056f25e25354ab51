<?xml version="1.0" encoding="UTF-8"?>
<!--
  The Fast DDS participant profile of the rrr_redundancy nodes.

  Every node of the suite loads it (rrr_redundancy/nodes/dds_profile.py) unless
  FASTRTPS_DEFAULT_PROFILES_FILE or FASTDDS_DEFAULT_PROFILES_FILE names another file.

  One change from Fast DDS's defaults: the participant lease is 3 s (announced every
  1 s) instead of 20 s (every 3 s). A node that dies without leaving the graph (SIGKILL,
  a crash, a power cut) is forgotten by the others within 3 s instead of 20 s, and a
  node can be restarted in its place that much sooner: one restarted while the others
  still hold the dead participant may receive nothing from them (docs/nodes.md, "A node
  killed and restarted").

  The lease is renewed by the participant's announcements, sent from Fast DDS's own
  threads, and by any message received from it, so a busy Python process does not lose
  it. A process stopped for longer than the lease (SIGSTOP, a debugger) is dropped and
  discovered again when it goes on.

  The transports are not set here: with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST,
  rmw_fastrtps (Jazzy) replaces them by its own shared memory and UDPv4 transports.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <participant profile_name="rrr_redundancy" is_default_profile="true">
      <rtps>
        <builtin>
          <discovery_config>
            <leaseDuration>
              <sec>3</sec>
            </leaseDuration>
            <leaseAnnouncement>
              <sec>1</sec>
            </leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
