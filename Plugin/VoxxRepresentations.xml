<ServerManagerConfiguration>
  <ProxyGroup name="representations">
    <RepresentationProxy name="VoxxRayCastRepresentation"
                         class="vtkVoxxVolumeRepresentation"
                         processes="client|renderserver|dataserver"
                         base_proxygroup="representations"
                         base_proxyname="UniformGridVolumeRepresentation">
      <Documentation>
        ParaView's volume representation of image data, rendered by the Voxx CPU ray caster
        (vtkVoxxRayCastMapper): alpha compositing, maximum or true per-channel mean along the
        rays, and one dye colour per channel for multichannel stacks.
      </Documentation>
      <IntVectorProperty name="VoxxBlendMode" command="SetVoxxBlendMode" number_of_elements="1"
                         default_values="0">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Alpha" />
          <Entry value="1" text="Maximum" />
          <Entry value="2" text="Mean" />
        </EnumerationDomain>
        <Documentation>
          Alpha: front-to-back compositing through the colour and opacity maps. Maximum: the
          largest value along each ray (per channel). Mean: the arithmetic mean of the samples
          inside the volume (per channel). Default: Alpha.
        </Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty name="VoxxSampleDistance" command="SetVoxxSampleDistance"
                            number_of_elements="1" default_values="0">
        <DoubleRangeDomain name="range" min="0" />
        <Documentation>
          Distance between samples along a ray in world units; 0 uses half the smallest
          spacing. Default: 0.
        </Documentation>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="VoxxEarlyTermination" command="SetEarlyTerminationOpacity"
                            number_of_elements="1" default_values="0.99">
        <DoubleRangeDomain name="range" min="0" max="1" />
        <Documentation>
          Alpha: a ray stops once its opacity reaches this value (1 = never). Default: 0.99.
        </Documentation>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="VoxxMeanRange" command="SetAverageIPScalarRange"
                            number_of_elements="2" default_values="-1e+38 1e+38">
        <Documentation>
          Mean: only samples whose values lie in this range (both ends included) are averaged,
          per channel, e.g. to leave the air out of a CT's mean; a ray with none is black. With
          a range, blocks holding no value in it are skipped. Default: every value.
        </Documentation>
      </DoubleVectorProperty>
      <IntVectorProperty name="VoxxEmptySpaceSkipping" command="SetEmptySpaceSkipping"
                         number_of_elements="1" default_values="1">
        <BooleanDomain name="bool" />
        <Documentation>
          Skip blocks that cannot change the image (the image is identical either way).
          Default: on.
        </Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="VoxxEmptySpaceBlockSize" command="SetEmptySpaceBlockSize"
                         number_of_elements="1" default_values="0" panel_visibility="advanced">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Automatic" />
          <Entry value="2" text="2" />
          <Entry value="4" text="4" />
          <Entry value="8" text="8" />
          <Entry value="16" text="16" />
        </EnumerationDomain>
        <Documentation>
          Edge in voxels of the blocks that empty-space skipping tests. Automatic: 4 up to
          2^25 voxels, 8 above. The image is the same for every size; only the speed changes.
        </Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="VoxxThreads" command="SetNumberOfThreads" number_of_elements="1"
                         default_values="0" panel_visibility="advanced">
        <IntRangeDomain name="range" min="0" max="1024" />
        <Documentation>Ray-casting threads; 0 uses every core. Default: 0.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="VoxxBackend" command="SetBackend" number_of_elements="1"
                         default_values="0" panel_visibility="advanced">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Auto" />
          <Entry value="1" text="CPU" />
          <Entry value="2" text="CUDA" />
        </EnumerationDomain>
        <Documentation>
          Where the rays are cast. Auto: on the GPU (CUDA) when this build has the CUDA backend
          and a device is present, else on the CPU. CUDA: on the GPU, falling back to the CPU
          with a warning when it cannot. The GPU's images match the CPU's within 1/255 (tested on
          an NVIDIA H100). Default: Auto.
        </Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="VoxxCUDAFiltering" command="SetCUDAFiltering" number_of_elements="1"
                         default_values="1" panel_visibility="advanced">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Exact" />
          <Entry value="1" text="Float" />
          <Entry value="2" text="Hardware" />
        </EnumerationDomain>
        <Documentation>
          How the GPU interpolates between voxels. Float (default): full-precision weights with
          fused multiply-adds (one-component volumes; others as Exact), on an NVIDIA H100 and
          H200 as close to the CPU image as Exact in every test scene (0.46/255 at worst) and
          1.3-1.4x faster on dense data. Exact: as the CPU does, to the bit. Hardware: the
          texture unit's filtering, the fastest, with 8-bit weights (up to 17.7/255 from the CPU
          image in single pixels).
        </Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="VoxxChannelColoring" command="SetChannelColoring"
                         number_of_elements="1" default_values="0">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Auto" />
          <Entry value="1" text="Color map" />
          <Entry value="2" text="Channel dyes" />
          <Entry value="3" text="Color map per channel" />
        </EnumerationDomain>
        <Documentation>
          Color map: ParaView's colour and opacity maps. Channel dyes: each component (up to 4)
          gets its own dye colour (blue, green, red, magenta) and automatic contrast from its
          0.1 and 99.9 percentiles. Color map per channel: each component its own colour map
          and opacity (Voxx Channel Color Maps; edit one in the Color Map Editor with its Edit
          button). Auto: dyes for 2 to 4 components, the colour map for one. Default: Auto.
        </Documentation>
      </IntVectorProperty>
      <ProxyProperty name="VoxxChannelLookupTables" command="AddChannelLookupTable"
                     clean_command="RemoveAllChannelLookupTables" repeatable="1"
                     number_of_elements="0" panel_widget="voxx_channel_color_maps">
        <ProxyGroupDomain name="groups">
          <Group name="lookup_tables" />
        </ProxyGroupDomain>
        <Documentation>
          Color map per channel: the colour maps (lookup tables, each with its opacity
          function) of the components, in order. The panel creates one per channel (named
          "ARRAY channel N", a dye ramp over the channel's range) when the mode is chosen;
          a component without one is drawn with its dye.
        </Documentation>
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility"
                                   property="VoxxChannelColoring" value="3" />
        </Hints>
      </ProxyProperty>
    </RepresentationProxy>

    <Extension name="UniformGridRepresentation">
      <Documentation>
        Adds "Voxx Ray Cast" to the representation types of image data.
      </Documentation>
      <RepresentationType subproxy="VoxxRayCastRepresentation" text="Voxx Ray Cast" />
      <SubProxy>
        <Proxy name="VoxxRayCastRepresentation" proxygroup="representations"
               proxyname="VoxxRayCastRepresentation" />
        <ShareProperties subproxy="VolumeRepresentation">
          <Exception name="Input" />
          <Exception name="Visibility" />
          <Exception name="Representation" />
        </ShareProperties>
        <ExposedProperties>
          <PropertyGroup label="Voxx Ray Cast">
            <Property name="VoxxBlendMode" />
            <Property name="VoxxSampleDistance" />
            <Property name="VoxxEarlyTermination" />
            <Property name="VoxxMeanRange" />
            <Property name="VoxxEmptySpaceSkipping" />
            <Property name="VoxxEmptySpaceBlockSize" />
            <Property name="VoxxThreads" />
            <Property name="VoxxBackend" />
            <Property name="VoxxCUDAFiltering" />
            <Property name="VoxxChannelColoring" />
            <Property name="VoxxChannelLookupTables" />
          </PropertyGroup>
        </ExposedProperties>
      </SubProxy>
    </Extension>
  </ProxyGroup>
</ServerManagerConfiguration>
