<?xml version="1.0" encoding="UTF-8"?>
<!-- bftsmpc DDS Security permissions (OMG DDS-Security 1.1), signed by scripts/make_security.sh.
     One grant per identity (subject of NAME_cert.pem): what it may publish; every identity may
     subscribe to every bftsmpc topic. Anything not allowed is denied. -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="scenario">
      <subject_name>CN=scenario,O=bftsmpc,C=DE</subject_name>
      <validity><not_before>2020-01-01T00:00:00</not_before><not_after>2040-01-01T00:00:00</not_after></validity>
      <allow_rule>
        <domains><id_range><min>0</min><max>101</max></id_range></domains>
        <publish><topics>
          <topic>bftsmpc/run_spec</topic>
          <topic>bftsmpc/run_control</topic>
          <topic>bftsmpc/run_summary</topic>
          <topic>bftsmpc/scenario_step</topic>
          <topic>bftsmpc/ego_state</topic>
          <topic>bftsmpc/tp_observation</topic>
          <topic>bftsmpc/candidate_trajectories</topic>
          <topic>bftsmpc/evidence</topic>
          <topic>bftsmpc/heartbeat</topic>
        </topics></publish>
        <subscribe><topics><topic>bftsmpc/*</topic></topics></subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
    <grant name="fusion">
      <subject_name>CN=fusion,O=bftsmpc,C=DE</subject_name>
      <validity><not_before>2020-01-01T00:00:00</not_before><not_after>2040-01-01T00:00:00</not_after></validity>
      <allow_rule>
        <domains><id_range><min>0</min><max>101</max></id_range></domains>
        <publish><topics>
          <topic>bftsmpc/opinion</topic>
          <topic>bftsmpc/heartbeat</topic>
        </topics></publish>
        <subscribe><topics><topic>bftsmpc/*</topic></topics></subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
    <grant name="belief">
      <subject_name>CN=belief,O=bftsmpc,C=DE</subject_name>
      <validity><not_before>2020-01-01T00:00:00</not_before><not_after>2040-01-01T00:00:00</not_after></validity>
      <allow_rule>
        <domains><id_range><min>0</min><max>101</max></id_range></domains>
        <publish><topics>
          <topic>bftsmpc/risk_assessment</topic>
          <topic>bftsmpc/heartbeat</topic>
        </topics></publish>
        <subscribe><topics><topic>bftsmpc/*</topic></topics></subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
    <grant name="planner">
      <subject_name>CN=planner,O=bftsmpc,C=DE</subject_name>
      <validity><not_before>2020-01-01T00:00:00</not_before><not_after>2040-01-01T00:00:00</not_after></validity>
      <allow_rule>
        <domains><id_range><min>0</min><max>101</max></id_range></domains>
        <publish><topics>
          <topic>bftsmpc/control_command</topic>
          <topic>bftsmpc/heartbeat</topic>
        </topics></publish>
        <subscribe><topics><topic>bftsmpc/*</topic></topics></subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
    <grant name="monitor">
      <subject_name>CN=monitor,O=bftsmpc,C=DE</subject_name>
      <validity><not_before>2020-01-01T00:00:00</not_before><not_after>2040-01-01T00:00:00</not_after></validity>
      <allow_rule>
        <domains><id_range><min>0</min><max>101</max></id_range></domains>
        <subscribe><topics><topic>bftsmpc/*</topic></topics></subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
