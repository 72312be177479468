<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS profile of swingfree_ros: every DDS packet stays on this machine.
  Only two transports exist: UDPv4 restricted to the loopback interface
  (127.0.0.1) and shared memory.  The builtin transports (UDP on every
  interface) are off, and discovery starts from loopback unicast peers.
  Used with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and a private
  ROS_DOMAIN_ID (see swingfree_ros/ros/environment.py).  On a real rig spread over
  several computers, do not use this profile (docs/ros.md, Networking).

  Each participant announces itself every 0.5 s instead of Fast DDS's 3 s: a
  participant that starts while others run learns of them from their next
  announcement, so a restarted node or a new observer finds the graph within
  half a second instead of up to three.  The lease (how long a silent
  participant is kept) stays at its default, 20 s.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>swingfree_udp_loopback</transport_id>
      <type>UDPv4</type>
      <interfaceWhiteList>
        <address>127.0.0.1</address>
      </interfaceWhiteList>
    </transport_descriptor>
    <transport_descriptor>
      <transport_id>swingfree_shm</transport_id>
      <type>SHM</type>
    </transport_descriptor>
  </transport_descriptors>

  <participant profile_name="swingfree_loopback" is_default_profile="true">
    <rtps>
      <useBuiltinTransports>false</useBuiltinTransports>
      <userTransports>
        <transport_id>swingfree_udp_loopback</transport_id>
        <transport_id>swingfree_shm</transport_id>
      </userTransports>
      <builtin>
        <discovery_config>
          <leaseAnnouncement>
            <sec>0</sec>
            <nanosec>500000000</nanosec>
          </leaseAnnouncement>
        </discovery_config>
        <initialPeersList>
          <locator>
            <udpv4>
              <address>127.0.0.1</address>
            </udpv4>
          </locator>
        </initialPeersList>
      </builtin>
    </rtps>
  </participant>
</profiles>
