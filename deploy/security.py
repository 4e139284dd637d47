"""mTLS and access control for the robot's Zenoh network.

``lagr certs DIR`` makes a certificate authority and one certificate per host
(its common name is the host's identity: ``router``, ``sim``, ``lowlevel``,
``eye-left``, ``eye-right``, ``planner``, ``tools``), and writes one secure
Zenoh config per host into ``DIR/zenoh/``:

* the router listens on TLS and requires a client certificate signed by the
  CA (mTLS); a client without one cannot open a session;
* the router's access-control list denies by default and lets each
  certificate publish only its own keys: only ``planner`` the motor command
  (``<ns>/planner/**``), only ``lowlevel`` the pose and hazards
  (``<ns>/lowlevel/**``), only ``sim`` the clock and the camera streams
  (``<ns>/clock``, ``<ns>/sim/**``); every host its own status, liveliness
  token and lock-step answers; ``tools`` (recorders, Foxglove bridges, the
  launcher) only the goal and the simulator controls. Everyone may subscribe
  to and query anything under ``<ns>``.

The same module writes the reference configs shipped in
``deploy/zenoh/secure/`` (certificates under ``/etc/lagr/tls``); a test keeps
them equal to what the code generates.
"""

from __future__ import annotations

import argparse
import datetime as dt
import ipaddress
import json
import re
from collections.abc import Sequence
from pathlib import Path

from cryptography import x509
from cryptography.hazmat.primitives import hashes, serialization
from cryptography.hazmat.primitives.asymmetric import ec
from cryptography.x509.oid import ExtendedKeyUsageOID, NameOID

from lagr.wire.keys import Keys

# identity (certificate CN) -> host key name (None: not a host)
IDENTITIES: dict[str, str | None] = {
    "router": "router",
    "sim": "sim",
    "lowlevel": "lowlevel",
    "eye-left": "eye/left",
    "eye-right": "eye/right",
    "planner": "planner",
    "tools": None,
}
TOOL_HOSTS = ("recorder", "ros2", "viewer", "replay")  # hosts that run as the tools identity
ROUTER_NAMES = ("localhost", "router")
ROUTER_IPS = ("127.0.0.1",)
VALID_DAYS = 3650
SHIPPED_CERT_DIR = "/etc/lagr/tls"
ALL_MESSAGES = ["put", "delete", "declare_subscriber", "query", "declare_queryable", "reply",
                "liveliness_token", "declare_liveliness_subscriber", "liveliness_query"]


def identity_for(host: str) -> str:
    """Certificate identity of a host name (``eye/left`` -> ``eye-left``)."""
    return host.replace("/", "-")


# --- certificates ------------------------------------------------------------


def _name(cn: str) -> x509.Name:
    return x509.Name([x509.NameAttribute(NameOID.ORGANIZATION_NAME, "LAGR robot"),
                      x509.NameAttribute(NameOID.COMMON_NAME, cn)])


def _write_key(path: Path, key: ec.EllipticCurvePrivateKey) -> None:
    path.write_bytes(key.private_bytes(serialization.Encoding.PEM, serialization.PrivateFormat.PKCS8,
                                       serialization.NoEncryption()))
    path.chmod(0o600)


def make_ca(out: Path) -> tuple[x509.Certificate, ec.EllipticCurvePrivateKey]:
    key = ec.generate_private_key(ec.SECP256R1())
    now = dt.datetime.now(dt.UTC)
    cert = (x509.CertificateBuilder().subject_name(_name("LAGR robot CA")).issuer_name(_name("LAGR robot CA"))
            .public_key(key.public_key()).serial_number(x509.random_serial_number())
            .not_valid_before(now - dt.timedelta(minutes=5)).not_valid_after(now + dt.timedelta(days=VALID_DAYS))
            .add_extension(x509.BasicConstraints(ca=True, path_length=0), critical=True)
            .add_extension(x509.KeyUsage(digital_signature=True, key_cert_sign=True, crl_sign=True,
                                         content_commitment=False, key_encipherment=False, data_encipherment=False,
                                         key_agreement=False, encipher_only=False, decipher_only=False),
                           critical=True)
            .sign(key, hashes.SHA256()))
    (out / "ca.pem").write_bytes(cert.public_bytes(serialization.Encoding.PEM))
    _write_key(out / "ca.key", key)
    return cert, key


def make_host_cert(out: Path, identity: str, ca: x509.Certificate, ca_key: ec.EllipticCurvePrivateKey,
                   dns: Sequence[str] = (), ips: Sequence[str] = ()) -> None:
    key = ec.generate_private_key(ec.SECP256R1())
    now = dt.datetime.now(dt.UTC)
    names = [x509.DNSName(identity), *(x509.DNSName(d) for d in dns),
             *(x509.IPAddress(ipaddress.ip_address(i)) for i in ips)]
    cert = (x509.CertificateBuilder().subject_name(_name(identity)).issuer_name(ca.subject)
            .public_key(key.public_key()).serial_number(x509.random_serial_number())
            .not_valid_before(now - dt.timedelta(minutes=5)).not_valid_after(now + dt.timedelta(days=VALID_DAYS))
            .add_extension(x509.SubjectAlternativeName(names), critical=False)
            .add_extension(x509.BasicConstraints(ca=False, path_length=None), critical=True)
            .add_extension(x509.ExtendedKeyUsage([ExtendedKeyUsageOID.SERVER_AUTH, ExtendedKeyUsageOID.CLIENT_AUTH]),
                           critical=False)
            .sign(ca_key, hashes.SHA256()))
    (out / f"{identity}.pem").write_bytes(cert.public_bytes(serialization.Encoding.PEM))
    _write_key(out / f"{identity}.key", key)


# --- access control ------------------------------------------------------------


def publish_keys(identity: str, ns: str) -> list[str]:
    """Key expressions ``identity`` may put on (ingress at the router)."""
    k = Keys(ns)
    host = IDENTITIES[identity]
    own = [k.lockstep_done(host)] if host and host != "router" else []
    if host:
        own.append(k.under_host(host))  # its status, and everything under its own name
    extra = {
        "sim": [k.clock(), k.sim_all(), k.can_all()],  # the vehicle's side of the CAN bus
        "lowlevel": [k.can_all()],  # drive frames to the vehicle
        "tools": [k.goal(), k.sim_control(), k.bench_all(), k.under_host("recorder")],
    }.get(identity, [])
    return own + extra


def acl_config(ns: str = "lagr") -> dict:
    """The router's ``access_control`` section: deny by default, allow per identity."""
    k = Keys(ns)
    rules = [
        # Everyone may receive anything (egress) and subscribe to or ask about anything under ns.
        {"id": "receive", "permission": "allow", "flows": ["egress"], "messages": ALL_MESSAGES,
         "key_exprs": [k.everything(), ns]},
        {"id": "listen", "permission": "allow", "flows": ["ingress"],
         "messages": ["declare_subscriber", "query", "declare_liveliness_subscriber", "liveliness_query"],
         "key_exprs": [k.everything(), ns]},
    ]
    subjects = []
    policies = [{"id": "everyone listens", "rules": ["receive", "listen"], "subjects": list(IDENTITIES)}]
    for identity, host in IDENTITIES.items():
        subjects.append({"id": identity, "cert_common_names": [identity]})
        own_rules = [f"{identity}: publish"]
        rules.append({"id": f"{identity}: publish", "permission": "allow", "flows": ["ingress"],
                      "messages": ["put", "delete"], "key_exprs": publish_keys(identity, ns)})
        if host:
            rules.append({"id": f"{identity}: liveliness", "permission": "allow", "flows": ["ingress"],
                          "messages": ["liveliness_token"],
                          "key_exprs": [k.alive(host), k.lockstep_member(host)]})
            own_rules.append(f"{identity}: liveliness")
        if identity == "tools":  # the recorder, the ROS 2 bridge, the viewer and a replay are hosts too
            rules.append({"id": "tools: liveliness", "permission": "allow", "flows": ["ingress"],
                          "messages": ["liveliness_token"], "key_exprs": [k.alive(t) for t in TOOL_HOSTS]})
            own_rules.append("tools: liveliness")
        if identity == "planner":  # serves the map on request
            rules.append({"id": "planner: map server", "permission": "allow", "flows": ["ingress"],
                          "messages": ["declare_queryable", "reply"], "key_exprs": [k.map()]})
            own_rules.append("planner: map server")
        policies.append({"id": identity, "rules": own_rules, "subjects": [identity]})
    return {"enabled": True, "default_permission": "deny", "rules": rules, "subjects": subjects,
            "policies": policies}


# --- configs -------------------------------------------------------------------


def secure_config(identity: str, cert_dir: str, ns: str = "lagr", listen: str = "tls/127.0.0.1:7447",
                  connect: str = "tls/127.0.0.1:7447") -> dict:
    """The Zenoh config of one identity, with certificates under ``cert_dir``."""
    tls: dict = {"root_ca_certificate": f"{cert_dir}/ca.pem"}
    if identity == "router":
        tls.update(listen_private_key=f"{cert_dir}/router.key", listen_certificate=f"{cert_dir}/router.pem",
                   enable_mtls=True)
        return {"mode": "router", "listen": {"endpoints": [listen]},
                "scouting": {"multicast": {"enabled": False}, "gossip": {"enabled": True}},
                "transport": {"link": {"protocols": ["tls"], "tls": tls}},
                "access_control": acl_config(ns)}
    tls.update(connect_private_key=f"{cert_dir}/{identity}.key", connect_certificate=f"{cert_dir}/{identity}.pem",
               enable_mtls=True, verify_name_on_connect=True)
    return {"mode": "client", "connect": {"endpoints": [connect]},
            "scouting": {"multicast": {"enabled": False}},
            "transport": {"link": {"tls": tls}}}


def render(config: dict, identity: str) -> str:
    header = (f"// Secure Zenoh config of '{identity}' (mTLS{', access control' if identity == 'router' else ''}).\n"
              "// Generated by `lagr certs`; regenerate rather than edit by hand.\n")
    text = json.dumps(config, indent=2)
    text = re.sub(r'"([A-Za-z_][A-Za-z0-9_]*)":', r"\1:", text)  # JSON5: plain keys, like the other configs
    text = re.sub(r"multicast: \{\s*enabled: false\s*\}", "multicast: { enabled: false }", text)
    return header + text + "\n"


def write_configs(out: Path, cert_dir: str, ns: str = "lagr", listen: str = "tls/127.0.0.1:7447",
                  connect: str = "tls/127.0.0.1:7447") -> dict[str, Path]:
    out.mkdir(parents=True, exist_ok=True)
    paths = {}
    for identity in IDENTITIES:
        path = out / f"{identity}.json5"
        path.write_text(render(secure_config(identity, cert_dir, ns, listen, connect), identity))
        paths[identity] = path
    return paths


def make_all(out: Path, ns: str = "lagr", router_ips: Sequence[str] = (), router_names: Sequence[str] = (),
             listen: str = "tls/127.0.0.1:7447", connect: str = "tls/127.0.0.1:7447") -> dict[str, Path]:
    """CA, host certificates and secure configs in ``out``; returns the configs."""
    out.mkdir(parents=True, exist_ok=True)
    ca, ca_key = make_ca(out)
    for identity in IDENTITIES:
        extra_dns = [*ROUTER_NAMES, *router_names] if identity == "router" else []
        extra_ips = [*ROUTER_IPS, *router_ips] if identity == "router" else []
        make_host_cert(out, identity, ca, ca_key, extra_dns, extra_ips)
    return write_configs(out / "zenoh", str(out.resolve()), ns, listen, connect)


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="lagr certs", description="Make a CA, one certificate per host and the "
                                "secure (mTLS + access control) Zenoh configs that use them.")
    p.add_argument("out", type=Path, help="directory for ca.pem, <host>.pem/.key and zenoh/<host>.json5")
    p.add_argument("--ns", default="lagr", help="key namespace the access-control list covers (default lagr)")
    p.add_argument("--router-ip", action="append", default=[], metavar="IP",
                   help="an address the router is reached at, put in its certificate (repeatable)")
    p.add_argument("--router-name", action="append", default=[], metavar="DNS",
                   help="a host name the router is reached at (repeatable)")
    p.add_argument("--listen", default="tls/127.0.0.1:7447", help="router's TLS endpoint in its config")
    p.add_argument("--connect", default="tls/127.0.0.1:7447", help="router endpoint in the hosts' configs")
    args = p.parse_args(argv)
    for ip in args.router_ip:
        try:
            ipaddress.ip_address(ip)
        except ValueError:
            p.error(f"--router-ip {ip!r} is not an IP address")
    configs = make_all(args.out, args.ns, args.router_ip, args.router_name, args.listen, args.connect)
    print(f"certificates in {args.out} (CA: {args.out / 'ca.pem'}; keep ca.key off the robot)")
    for identity, path in configs.items():
        print(f"  {identity:<9} {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
