{#- sources/buildDescription.xml of the FMI 3.0 FMU (FMI 3.0 2.4.10, 2.5.1.3): what to compile, so
    that an importer (fmpy compile) rebuilds the binary from sources/. -#}
<?xml version="1.0" encoding="UTF-8"?>
<!-- {{ resolved.generated }} -->
<fmiBuildDescription fmiVersion="3.0">
  <BuildConfiguration modelIdentifier={{ identifier | a }}>
    <SourceFileSet language="C99">
{% for f in sources %}
      <SourceFile name={{ f | a }}/>
{% endfor %}
    </SourceFileSet>
  </BuildConfiguration>
</fmiBuildDescription>
