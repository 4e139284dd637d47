"""The vehicle and what it speaks: vehicle profiles (``vehicle_profile``, ``vehicles/``), the CAN databases of
the lagr and AgileX protocols, python-can's ``zenoh`` interface and its membership, NMEA GPS sentences and
the geodetic conversions they need."""
