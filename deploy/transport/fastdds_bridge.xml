<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS on the bridge network of docker-compose.bridge.yml: UDPv4 only (the builtin
     shared-memory transport off, data sharing off), discovery by unicast to the four fixed
     container addresses (no multicast: the metatraffic unicast locator replaces the multicast
     one, the initial peers replace the multicast peer). Keep the addresses in step with the
     ipv4_address entries of docker-compose.bridge.yml. -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>udp_only</transport_id>
      <type>UDPv4</type>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="bftsmpc_bridge" is_default_profile="true">
    <rtps>
      <userTransports><transport_id>udp_only</transport_id></userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
      <builtin>
        <metatrafficUnicastLocatorList>
          <locator><udpv4/></locator>
        </metatrafficUnicastLocatorList>
        <initialPeersList>
          <locator><udpv4><address>10.89.7.11</address></udpv4></locator>
          <locator><udpv4><address>10.89.7.12</address></udpv4></locator>
          <locator><udpv4><address>10.89.7.13</address></udpv4></locator>
          <locator><udpv4><address>10.89.7.14</address></udpv4></locator>
        </initialPeersList>
      </builtin>
    </rtps>
  </participant>
  <data_writer profile_name="bftsmpc_bridge_writer" is_default_profile="true">
    <qos><data_sharing><kind>OFF</kind></data_sharing></qos>
  </data_writer>
  <data_reader profile_name="bftsmpc_bridge_reader" is_default_profile="true">
    <qos><data_sharing><kind>OFF</kind></data_sharing></qos>
  </data_reader>
</profiles>
