"""`visuomotor certs DIR`: the certificates of secure mode, made with ``cryptography`` (the
well-kept library Python's own TLS tooling builds on): one CA, and for every identity of
:mod:`schemas.acl` and every host's router a key and a certificate the CA signed, its common
name the identity (what zenoh's access control matches) and ``localhost`` plus the host's names
as subject alternative names (what a client checks when it connects to a router).
"""

from __future__ import annotations

import datetime as dt
import ipaddress
import json
from pathlib import Path

from cryptography import x509
from cryptography.exceptions import InvalidSignature
from cryptography.hazmat.primitives import hashes, serialization
from cryptography.hazmat.primitives.asymmetric import ec
from cryptography.x509.oid import ExtendedKeyUsageOID, NameOID

from schemas import acl
from services.runtime import zenoh_config

CA = "ca"
ROUTER_PREFIX = "router-"
LOCAL_NAMES = ("localhost", "127.0.0.1")


def _name(common_name: str) -> x509.Name:
    return x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, common_name)])


def _write(
    folder: Path, name: str, key: ec.EllipticCurvePrivateKey, cert: x509.Certificate
) -> None:
    (folder / f"{name}-key.pem").write_bytes(
        key.private_bytes(
            serialization.Encoding.PEM,
            serialization.PrivateFormat.PKCS8,
            serialization.NoEncryption(),
        )
    )
    (folder / f"{name}.pem").write_bytes(cert.public_bytes(serialization.Encoding.PEM))


def _alt_names(names: tuple[str, ...]) -> x509.SubjectAlternativeName:
    general: list[x509.GeneralName] = []
    for name in dict.fromkeys(names):
        try:
            general.append(x509.IPAddress(ipaddress.ip_address(name)))
        except ValueError:
            general.append(x509.DNSName(name))
    return x509.SubjectAlternativeName(general)


class Authority:
    """A CA in a folder: it signs one certificate per identity."""

    def __init__(self, folder: Path, days: int = 365, common_name: str = "visuomotor CA") -> None:
        folder.mkdir(parents=True, exist_ok=True)
        self.folder = folder
        self.key = ec.generate_private_key(ec.SECP256R1())
        now = dt.datetime.now(dt.UTC)
        self.cert = (
            x509.CertificateBuilder()
            .subject_name(_name(common_name))
            .issuer_name(_name(common_name))
            .public_key(self.key.public_key())
            .serial_number(x509.random_serial_number())
            .not_valid_before(now - dt.timedelta(minutes=5))
            .not_valid_after(now + dt.timedelta(days=days))
            .add_extension(x509.BasicConstraints(ca=True, path_length=0), critical=True)
            .sign(self.key, hashes.SHA256())
        )
        _write(folder, CA, self.key, self.cert)

    def issue(
        self,
        common_name: str,
        hosts: tuple[str, ...] = (),
        days: int = 365,
        valid_from_days: int = 0,
    ) -> Path:
        """Key and certificate ``<common_name>.pem`` for one identity; the certificate's path.
        ``valid_from_days`` moves its validity (a negative span past ``days`` makes an expired
        one, for tests)."""
        key = ec.generate_private_key(ec.SECP256R1())
        start = dt.datetime.now(dt.UTC) + dt.timedelta(days=valid_from_days)
        usage = [ExtendedKeyUsageOID.SERVER_AUTH, ExtendedKeyUsageOID.CLIENT_AUTH]
        cert = (
            x509.CertificateBuilder()
            .subject_name(_name(common_name))
            .issuer_name(self.cert.subject)
            .public_key(key.public_key())
            .serial_number(x509.random_serial_number())
            .not_valid_before(start - dt.timedelta(minutes=5))
            .not_valid_after(start + dt.timedelta(days=days))
            .add_extension(_alt_names((*LOCAL_NAMES, *hosts)), critical=False)
            .add_extension(x509.ExtendedKeyUsage(usage), critical=False)
            .sign(self.key, hashes.SHA256())
        )
        _write(self.folder, common_name, key, cert)
        return self.folder / f"{common_name}.pem"


def verify(cert_path: Path, ca_path: Path) -> str:
    """The common name of a certificate the CA signed and that is valid now; a ValueError says
    why not."""
    cert = x509.load_pem_x509_certificate(cert_path.read_bytes())
    ca = x509.load_pem_x509_certificate(ca_path.read_bytes())
    try:
        cert.verify_directly_issued_by(ca)
    except (ValueError, TypeError, InvalidSignature) as exc:
        raise ValueError(f"{cert_path.name} is not signed by {ca_path.name}") from exc
    now = dt.datetime.now(dt.UTC)
    if not cert.not_valid_before_utc <= now <= cert.not_valid_after_utc:
        raise ValueError(f"{cert_path.name} is not valid now (until {cert.not_valid_after_utc})")
    return str(cert.subject.get_attributes_for_oid(NameOID.COMMON_NAME)[0].value)


def make(
    folder: Path,
    robots: tuple[str, ...],
    hosts: dict[str, tuple[str, ...]],
    router_endpoint: str,
    days: int = 365,
) -> list[Path]:
    """A CA, a certificate per identity and per host's router (``router-<host>``, with the
    host's names), and a client config per identity for ``router_endpoint``; the files."""
    folder = folder.resolve()
    authority = Authority(folder, days)
    made = [folder / f"{CA}.pem"]
    for host, names in hosts.items():
        made.append(authority.issue(f"{ROUTER_PREFIX}{host}", names, days))
    for name in (acl.identity(kind, robot) for kind, robot in acl.identities(robots)):
        made.append(authority.issue(name, (), days))
        config = folder / f"client-{name}.json5"
        tls = zenoh_config.secure_client_json(folder, name, router_endpoint)
        config.write_text(json.dumps(tls, indent=2) + "\n")
        made.append(config)
    return made


def router_names(folder: Path) -> list[str]:
    """The routers' common names among the certificates in ``folder``."""
    return sorted(
        p.stem for p in folder.glob(f"{ROUTER_PREFIX}*.pem") if not p.stem.endswith("-key")
    )


def client_identities(folder: Path) -> list[tuple[str, str]]:
    """The ``(kind, robot)`` of every client certificate in ``folder``."""
    found = []
    for path in sorted(folder.glob("*.pem")):
        name = path.stem
        if name == CA or name.endswith("-key") or name.startswith(ROUTER_PREFIX):
            continue
        found.append(acl.parse_identity(name))
    return found
