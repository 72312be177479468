<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS profile of swingfree_ros: every DDS packet stays on this machine.
  One transport exists: UDPv4 restricted to the loopback interface
  (127.0.0.1).  The builtin transports (UDP on every interface, shared
  memory) are off, and discovery starts from loopback unicast peers.  Shared
  memory is left out on purpose: a participant killed with SIGKILL leaves its
  port files behind, and a node started again on the same port may then never
  receive a message (a fault the package's own tests make).
  Used with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and a private
  ROS_DOMAIN_ID (see swingfree_ros/ros_env.py).  On a real rig spread over
  several computers, do not use this profile (docs/ros.md, Networking).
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
  </transport_descriptors>

  <participant profile_name="swingfree_loopback" is_default_profile="true">
    <rtps>
      <useBuiltinTransports>false</useBuiltinTransports>
      <userTransports>
        <transport_id>swingfree_udp_loopback</transport_id>
      </userTransports>
      <builtin>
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
