<?xml version="1.0" encoding="UTF-8" ?>
<!-- Cyclone DDS on the bridge network of docker-compose.bridge.yml: no multicast, discovery by
     unicast to the four fixed container addresses (keep them in step with the ipv4_address
     entries there). Cyclone's shared memory (iceoryx) is off by default and stays off. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <Peers>
        <Peer address="10.89.7.11"/>
        <Peer address="10.89.7.12"/>
        <Peer address="10.89.7.13"/>
        <Peer address="10.89.7.14"/>
      </Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
