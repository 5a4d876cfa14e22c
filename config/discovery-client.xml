<?xml version="1.0" encoding="UTF-8" ?>
<!--
  armada participant profile "armada_discovery_client": discovery through a Fast DDS
  Discovery Server (fast-discovery-server, package fastdds-tools) instead of
  multicast, for robots on Wi-Fi or fleets larger than one LAN's multicast.
  Set the server's address below (the site server running
  armada-discovery-server.service). The GUID prefix must match the server's
  -i <id>: id 0 is 44.53.00.5f.45.50.52.4f.53.49.4d.41.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>armada_client_udp</transport_id>
        <type>UDPv4</type>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>armada_client_shm</transport_id>
        <type>SHM</type>
        <!-- 4 MiB: the 512 KiB default overflows with 13 topics and camera frames in flight. -->
        <segment_size>4194304</segment_size>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="armada_discovery_client">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>armada_client_shm</transport_id>
          <transport_id>armada_client_udp</transport_id>
        </userTransports>
        <builtin>
          <discovery_config>
            <discoveryProtocol>CLIENT</discoveryProtocol>
            <discoveryServersList>
              <RemoteServer prefix="44.53.00.5f.45.50.52.4f.53.49.4d.41">
                <metatrafficUnicastLocatorList>
                  <locator>
                    <udpv4>
                      <address>127.0.0.1</address>
                      <port>11811</port>
                    </udpv4>
                  </locator>
                </metatrafficUnicastLocatorList>
              </RemoteServer>
            </discoveryServersList>
            <leaseDuration><sec>10</sec></leaseDuration>
            <leaseAnnouncement><sec>3</sec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
