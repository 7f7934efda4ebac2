<?xml version="1.0" encoding="UTF-8"?>
<!-- DDS on this host only: what mns up, mns demo and the tests give Fast DDS (through
     FASTDDS_DEFAULT_PROFILES_FILE) when ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and the
     user names no profile of their own. Shared memory between processes, UDP on the
     loopback interface only: no socket is bound to 0.0.0.0 or a LAN address. -->
<dds xmlns="http://www.eprosima.com">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>mns_loopback_udp</transport_id>
        <type>UDPv4</type>
        <maxInitialPeersRange>32</maxInitialPeersRange>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>mns_shm</transport_id>
        <type>SHM</type>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="mns_localhost_only" is_default_profile="true">
      <rtps>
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
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>mns_shm</transport_id>
          <transport_id>mns_loopback_udp</transport_id>
        </userTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
