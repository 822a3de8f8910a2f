"""An .ssp file opened for reading: the zip archive, its XML members parsed with their
line numbers, and every problem an ``SspError`` naming the .ssp file, the member, the
element and its line.
"""
from __future__ import annotations

import hashlib
import os
import re
import shutil
import tempfile
import zipfile
from pathlib import Path, PurePosixPath

from lxml import etree

from cosim.core.cache import cache_root
from cosim.core.archives import check_members, extract_members, private_folder, read_member
from cosim.core.errors import SspError

SSD_MEMBER = "SystemStructure.ssd"

#: the SSP 1.0 namespaces, by the prefixes the standard uses
NS = {
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "ssm": "http://ssp-standard.org/SSP1/SystemStructureParameterMapping",
    "ssb": "http://ssp-standard.org/SSP1/SystemStructureSignalDictionary",
}


def local_name(element: etree._Element) -> str:
    """The tag without its namespace: ``Connection``."""
    return etree.QName(element).localname


def describe(element: etree._Element, *attributes: str) -> str:
    """``<Connection startElement="a" ...>``: the element as a message names it."""
    shown = " ".join(f'{a}="{element.get(a)}"' for a in attributes if element.get(a) is not None)
    return f"<{local_name(element)}{' ' + shown if shown else ''}>"


def syntax_problem(error: etree.XMLSyntaxError) -> str:
    """lxml's message without the ", line L, column C" it appends (the line is named
    before it): ``Premature end of data in tag x line 2 (column 7)``."""
    problem = re.sub(r", line \d+, column \d+$", "", error.msg or str(error))
    column = error.position[1] if error.position else None
    return f"{problem} (column {column})" if column else problem


class SspArchive:
    """A checked .ssp zip archive."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.name = str(path)
        self.made: Path | None = None        # the cache folder extracted() made
        if not self.path.is_file():
            raise SspError(self.name, "no such file" if not self.path.exists()
                           else "is not a file")
        if not zipfile.is_zipfile(self.path):
            raise SspError(self.name, "is not an SSP (not a zip archive)")
        try:
            with zipfile.ZipFile(self.path) as archive:
                check_members(archive, self._refusal)    # names, kinds, sizes: first
                self.members = archive.namelist()
        except zipfile.BadZipFile as error:
            raise SspError(self.name, f"is not a valid zip archive ({error})") from None

    def _refusal(self, problem: str) -> SspError:
        return SspError(self.name, problem)

    def error(self, problem: str, member: str | None = None,
              element: etree._Element | None = None, *attributes: str) -> SspError:
        """An SspError at ``element`` (its line) of ``member``."""
        return SspError(self.name, problem, member=member,
                        line=element.sourceline if element is not None else None,
                        element=describe(element, *attributes) if element is not None else None)

    def has(self, member: str) -> bool:
        return member in self.members

    def read(self, member: str) -> bytes:
        if not self.has(member):
            raise SspError(self.name, f"has no {member}")
        with zipfile.ZipFile(self.path) as archive:
            return read_member(archive, member, self._refusal,
                               "xml_bytes" if member.endswith((".ssd", ".ssv", ".ssm", ".ssb",
                                                                ".xml")) else "member_bytes")

    def read_xml(self, member: str, what: str = "") -> etree._Element:
        """The root element of an XML member; a syntax error names its line."""
        if not self.has(member):
            raise SspError(self.name, f"has no {member}{what}")
        parser = etree.XMLParser(resolve_entities=False, no_network=True)
        try:
            return etree.fromstring(self.read(member), parser)
        except etree.XMLSyntaxError as error:
            raise SspError(self.name, f"XML syntax error: {syntax_problem(error)}",
                           member=member, line=error.lineno) from None

    def resolve(self, base_member: str, uri: str) -> str:
        """The member a relative URI of ``base_member`` names (``resources/x.fmu``); an
        SspError for a URI that leaves the archive (absolute, a drive, '..' above its root)."""
        if uri.startswith("file:"):
            uri = uri[len("file:"):]
        if uri.startswith(("/", "\\")) or re.match(r"^[A-Za-z]:", uri) or "\\" in uri \
                or "\0" in uri:
            raise SspError(self.name, f"the reference {uri!r} is not a relative path inside "
                           f"the archive", member=base_member)
        folder = PurePosixPath(base_member).parent
        parts: list[str] = []
        for part in (folder / uri).parts:
            if part == "..":
                if not parts:
                    raise SspError(self.name, f"the reference {uri!r} leaves the archive "
                                   f"('..' above its root)", member=base_member)
                parts.pop()
            elif part not in (".", ""):
                parts.append(part)
        return "/".join(parts)

    def digest(self) -> str:
        hasher = hashlib.sha256()
        with open(self.path, "rb") as stream:
            for chunk in iter(lambda: stream.read(1 << 20), b""):
                hasher.update(chunk)
        return hasher.hexdigest()[:20]

    def sizes(self, members: list[str]) -> dict[str, int]:
        """The uncompressed size of each of ``members``."""
        with zipfile.ZipFile(self.path) as archive:
            return {m: archive.getinfo(m).file_size for m in members}

    def extract(self, members: list[str], folder: Path) -> None:
        """Write ``members`` under ``folder`` (their paths inside the archive kept, never
        outside ``folder``, never through a link): extracted into a temporary folder in
        ``folder`` first, then each renamed into place; the temporary folder is removed
        however it ends."""
        folder.mkdir(parents=True, exist_ok=True)
        temporary = Path(tempfile.mkdtemp(prefix=".tmp-", dir=folder))
        try:
            extract_members(self.path, temporary, self._refusal, members)
            for member in members:
                target = folder / member
                for parent in [*reversed(target.relative_to(folder).parents)][1:]:
                    if (folder / parent).is_symlink():
                        raise SspError(self.name, f"cannot write {member} into {folder}: "
                                       f"{folder / parent} is a symbolic link")
                    (folder / parent).mkdir(exist_ok=True)
                os.replace(temporary / member, target)   # replaces a link, never follows it
        finally:
            shutil.rmtree(temporary, ignore_errors=True)

    def extracted(self, members: list[str]) -> Path:
        """A cache folder holding ``members`` extracted (``$COSIM_CACHE/ssp/<hash>``, by
        the archive's contents; made once, under a temporary name then renamed)."""
        folder = cache_root() / "ssp" / self.digest()

        sizes = self.sizes(members)

        def complete() -> bool:                   # a truncated copy is not complete
            return all((folder / m).is_file() and (folder / m).stat().st_size == sizes[m]
                       for m in members)

        if complete():
            return folder
        private_folder(folder.parent)              # the cache is private (docs/security.md)
        temporary = Path(tempfile.mkdtemp(prefix=".tmp-", dir=folder.parent))
        try:
            extract_members(self.path, temporary, self._refusal, members)
            try:
                os.replace(temporary, folder)      # atomic; fails if the folder is there
                self.made = folder
            except OSError:
                if not complete():                 # not another process's whole copy
                    shutil.rmtree(folder, ignore_errors=True)
                    os.replace(temporary, folder)
        finally:
            shutil.rmtree(temporary, ignore_errors=True)
        return folder

    def discard(self) -> None:
        """Remove the cache folder ``extracted`` made in this process, once the SSP is
        refused (nothing of a refused SSP stays in the cache)."""
        if self.made is not None:
            shutil.rmtree(self.made, ignore_errors=True)
            self.made = None
