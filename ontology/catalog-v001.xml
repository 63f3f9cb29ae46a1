<?xml version="1.0" encoding="UTF-8" standalone="no"?>
<!-- Maps every import IRI of the SSS modules to its local file, so that
     Protégé (and any OASIS XML catalog aware tool) opens sss.ttl offline. -->
<catalog prefer="public" xmlns="urn:oasis:names:tc:entity:xmlns:xml:catalog">
    <uri id="sss" name="https://w3id.org/sss/ontology" uri="sss.ttl"/>
    <uri id="core" name="https://w3id.org/sss/ontology/core" uri="core.ttl"/>
    <uri id="hdm" name="https://w3id.org/sss/ontology/hdm" uri="hdm.ttl"/>
    <uri id="robot" name="https://w3id.org/sss/ontology/robot" uri="robot.ttl"/>
    <uri id="space" name="https://w3id.org/sss/ontology/space" uri="space.ttl"/>
    <uri id="rcc8" name="https://w3id.org/sss/ontology/rcc8" uri="rcc8.ttl"/>
    <uri id="usar" name="https://w3id.org/sss/ontology/usar" uri="usar.ttl"/>
    <uri id="sss-v" name="https://w3id.org/sss/ontology/2026-12-17" uri="sss.ttl"/>
    <uri id="core-v" name="https://w3id.org/sss/ontology/2026-12-17/core" uri="core.ttl"/>
    <uri id="hdm-v" name="https://w3id.org/sss/ontology/2026-12-17/hdm" uri="hdm.ttl"/>
    <uri id="robot-v" name="https://w3id.org/sss/ontology/2026-12-17/robot" uri="robot.ttl"/>
    <uri id="space-v" name="https://w3id.org/sss/ontology/2026-12-17/space" uri="space.ttl"/>
    <uri id="rcc8-v" name="https://w3id.org/sss/ontology/2026-12-17/rcc8" uri="rcc8.ttl"/>
    <uri id="usar-v" name="https://w3id.org/sss/ontology/2026-12-17/usar" uri="usar.ttl"/>
</catalog>
