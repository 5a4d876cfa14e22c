<?xml version="1.0" encoding="UTF-8" ?>
<!--
  armada participant profile "armada_lan": robots, operators and services on one
  wired LAN with multicast. Simple discovery (multicast SPDP), UDPv4 for traffic
  between hosts and SHM inside a host.
  To keep DDS off other networks of a host, uncomment interfaceWhiteList and list
  the LAN addresses of this host (IP addresses only; names are not accepted).
  Do not run tests with this profile: it sends multicast on every interface.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>armada_lan_udp</transport_id>
        <type>UDPv4</type>
        <!--
        <interfaceWhiteList>
          <address>192.0.2.10</address>
        </interfaceWhiteList>
        -->
        <maxInitialPeersRange>32</maxInitialPeersRange>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>armada_lan_shm</transport_id>
        <type>SHM</type>
        <!-- 4 MiB: the 512 KiB default overflows with 13 topics and camera frames in flight. -->
        <segment_size>4194304</segment_size>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="armada_lan">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>armada_lan_shm</transport_id>
          <transport_id>armada_lan_udp</transport_id>
        </userTransports>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>10</sec></leaseDuration>
            <leaseAnnouncement><sec>3</sec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
